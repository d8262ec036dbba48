//! One packing run on a blocking thread: deposit disc by disc, stream batches by count and by
//! time, report progress, check the cancel flag between discs, end with the descriptors.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use super::request::Job;
use super::Sinks;
use crate::analysis;
use crate::deposit::Deposition;
use crate::geometry::Particle;
use crate::msgs::polypack_msgs::{Descriptors, RunStatus};
use crate::transport::{Batch, Body};

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Every disc was deposited and published.
    Done,
    /// Stopped by a cancel (or the node shutting down) after publishing this many discs.
    Cancelled(u64),
    /// The deposition could not go on.
    Failed,
}

/// The wire form of the descriptors of a finished run of `n_particles` discs.
pub fn descriptors_msg(
    request_id: &str,
    d: &analysis::Descriptors,
    n_particles: u64,
) -> Descriptors {
    Descriptors {
        request_id: request_id.to_owned(),
        window_y0: d.window[0],
        window_y1: d.window[1],
        solid_fraction: d.solid_fraction,
        coordination: d.coordination,
        anisotropy: d.anisotropy,
        anisotropy_half: d.anisotropy_half,
        psi4: d.psi4,
        psi6: d.psi6,
        contact_distance_ratio: d.contact_distance_ratio,
        n_contacts: d.n_contacts as u64,
        c_u_analytic: d.c_u_analytic.unwrap_or(f64::NAN),
        c_u_sample: d.c_u_sample.unwrap_or(f64::NAN),
        n_particles,
        p_k_k: d.p_k.keys().copied().collect(),
        p_k: d.p_k.values().copied().collect(),
        p_theta_deg: d.p_theta.theta_deg.clone(),
        p_theta: d.p_theta.p.clone(),
    }
}

struct Stream<'a> {
    job: &'a Job,
    sinks: &'a Sinks,
    total: u64,
    sent: usize,
    sequence: u64,
    last: Instant,
}

impl Stream<'_> {
    fn status(&self, state: u8, message: String) {
        self.sinks.status(&RunStatus {
            request_id: self.job.request_id.clone(),
            state,
            deposited: self.sent as u64,
            total: self.total,
            message,
        });
    }

    /// Publish the discs deposited since the last batch (nothing if there are none).
    fn flush(&mut self, discs: &[Particle]) {
        if discs.len() == self.sent {
            return;
        }
        self.sinks.publish(Body::Batch(Batch {
            request_id: &self.job.request_id,
            sequence: self.sequence,
            first_id: self.sent as u32,
            particles: &discs[self.sent..],
        }));
        self.sequence += 1;
        self.sent = discs.len();
        self.last = Instant::now();
        self.status(RunStatus::RUNNING, String::new());
    }
}

/// Run `job` to its end, publishing everything on `sinks`; `cancel` is checked between discs.
pub fn execute(job: &Job, sinks: &Sinks, cancel: &AtomicBool) -> Outcome {
    let mut s = Stream {
        job,
        sinks,
        total: job.psd.n_particles(),
        sent: 0,
        sequence: 0,
        last: Instant::now(),
    };
    s.status(RunStatus::RUNNING, String::new());
    let mut dep = match Deposition::new(&job.spec) {
        Ok(d) => d,
        Err(e) => {
            s.status(RunStatus::FAILED, e.to_string());
            return Outcome::Failed;
        }
    };
    let mut discs: Vec<Particle> = Vec::with_capacity(dep.total());
    loop {
        if cancel.load(Ordering::Relaxed) {
            s.flush(&discs);
            s.status(
                RunStatus::CANCELLED,
                format!("cancelled after {} discs", s.sent),
            );
            return Outcome::Cancelled(s.sent as u64);
        }
        match dep.next() {
            None => break,
            Some(Ok(p)) => discs.push(p),
            Some(Err(e)) => {
                s.flush(&discs);
                s.status(RunStatus::FAILED, e.to_string());
                return Outcome::Failed;
            }
        }
        if discs.len() - s.sent >= job.batch || s.last.elapsed() >= job.period {
            s.flush(&discs);
        }
    }
    s.flush(&discs);
    let message = match crate::output::pack::describe(&discs, dep.periodic_box().width, &job.psd) {
        Ok(d) => {
            let msg = descriptors_msg(&job.request_id, &d, discs.len() as u64);
            sinks.publish(Body::Descriptors(&msg));
            String::new()
        }
        Err(e) => format!("no descriptors: {e}"),
    };
    s.status(RunStatus::DONE, message);
    Outcome::Done
}
