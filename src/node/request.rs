//! Turning a received `PackingRequest` into a validated run: every field checked with the
//! same [`ParamError`] texts as `polypack pack` (names as the CLI spells them), plus the
//! node's own limits. A request can only describe a packing; it never names a file.

use std::time::Duration;

use crate::config::{NodeConfig, MAX_BATCH, MAX_BATCH_PERIOD_MS};
use crate::deposit::{check_width, PackSpec, Protocol};
use crate::msgs::cdr::CdrReader;
use crate::msgs::polypack_msgs::PackingRequest;
use crate::msgs::RosMessage;
use crate::psd::{Psd, PsdError, PsdParams, Spacing};
use crate::validate::ParamError;

/// Longest `request_id`, bytes.
pub const MAX_REQUEST_ID: usize = 128;

/// A validated request, ready to run.
#[derive(Debug, Clone)]
pub struct Job {
    /// The client's id of the run.
    pub request_id: String,
    /// The packing to build (d_max = 1).
    pub spec: PackSpec,
    /// The size distribution (gives N_p and the analytic C_u).
    pub psd: Psd,
    /// Discs per batch (≥ 1).
    pub batch: usize,
    /// Longest time between two batches.
    pub period: Duration,
}

/// Why a request is refused: the id to answer to (as far as it could be read) and the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejection {
    /// The `request_id` of the refused request (empty when unreadable).
    pub request_id: String,
    /// What was wrong, in the CLI's words.
    pub reason: String,
}

/// The `request_id` of a payload that may not decode: the first CDR string after the
/// encapsulation header, if it reads as UTF-8 of at most [`MAX_REQUEST_ID`] bytes.
pub fn salvage_request_id(cdr: &[u8]) -> String {
    cdr.get(4..)
        .and_then(|body| CdrReader::new(body).read_string().ok())
        .filter(|s| s.len() <= MAX_REQUEST_ID)
        .unwrap_or_default()
}

/// Require a request id of 1 to [`MAX_REQUEST_ID`] bytes without control characters.
pub fn check_request_id(id: &str) -> Result<(), ParamError> {
    if id.is_empty() || id.len() > MAX_REQUEST_ID || id.chars().any(char::is_control) {
        return Err(ParamError::new(
            "request_id",
            format!("{id:?}"),
            format!("1 to {MAX_REQUEST_ID} bytes without control characters"),
        ));
    }
    Ok(())
}

fn optional(name: &str, v: u32, max: u32, default: u32) -> Result<u32, ParamError> {
    match v {
        0 => Ok(default),
        v if v <= max => Ok(v),
        v => Err(ParamError::new(
            name,
            v,
            format!("0 (node default) or an integer in [1, {max}]"),
        )),
    }
}

/// Decode and validate one request payload against the node's `config`.
pub fn parse_request(cdr: &[u8], config: &NodeConfig) -> Result<Job, Rejection> {
    let max_bytes = config.limits.max_payload_bytes as usize;
    let reject = |reason: String| Rejection {
        request_id: salvage_request_id(cdr),
        reason,
    };
    if cdr.len() > max_bytes {
        return Err(reject(
            ParamError::new(
                "payload",
                format!("{} bytes", cdr.len()),
                format!("at most {max_bytes} bytes (limits.max_payload_bytes)"),
            )
            .to_string(),
        ));
    }
    let req = PackingRequest::decode(cdr).map_err(|e| {
        reject(
            ParamError::new(
                "request",
                format!("{} bytes", cdr.len()),
                format!("a CDR-encoded {} ({e})", PackingRequest::ROS_TYPE_NAME),
            )
            .to_string(),
        )
    })?;
    validate(&req, config).map_err(|e| Rejection {
        request_id: req.request_id.clone(),
        reason: e.to_string(),
    })
}

/// The pack parameters of a request, unvalidated.
pub fn request_spec(req: &PackingRequest) -> Result<PackSpec, ParamError> {
    let protocol: Protocol = req.protocol.parse()?;
    let spacing = match req.spacing.as_str() {
        "linear" => Spacing::Linear,
        "geometric" => Spacing::Geometric,
        other => return Err(ParamError::new("spacing", other, "linear or geometric")),
    };
    Ok(PackSpec {
        psd: PsdParams {
            span: req.span,
            a: req.a,
            b: req.b,
            d_max: 1.0,
            classes: req.classes,
            spacing,
            per_class_min: req.per_class_min,
            n_min: req.n_min,
            n_max: req.n_max,
        },
        protocol,
        width: req.width,
        seed: req.seed,
    })
}

/// Check every field of a decoded request; the error is the one `polypack pack` gives for the
/// same value, or names the node limit it exceeds.
pub fn validate(req: &PackingRequest, config: &NodeConfig) -> Result<Job, PsdError> {
    check_request_id(&req.request_id)?;
    let spec = request_spec(req)?;
    spec.psd.validate()?;
    check_width(spec.width)?;
    let ceiling = config.limits.max_particles;
    if spec.psd.n_max > ceiling {
        return Err(ParamError::new(
            "n-max",
            spec.psd.n_max,
            format!("an integer in [1, {ceiling}] (this node's limits.max_particles)"),
        )
        .into());
    }
    let batch = optional(
        "batch_size",
        req.batch_size,
        MAX_BATCH,
        config.batching.count,
    )?;
    let period_ms = optional(
        "batch_period_ms",
        req.batch_period_ms,
        MAX_BATCH_PERIOD_MS,
        config.batching.period_ms,
    )?;
    let psd = Psd::new(spec.psd)?;
    Ok(Job {
        request_id: req.request_id.clone(),
        spec,
        psd,
        batch: batch as usize,
        period: Duration::from_millis(period_ms.into()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn good() -> PackingRequest {
        PackingRequest {
            request_id: "r1".into(),
            protocol: "potential".into(),
            span: 0.5,
            a: 1.0,
            b: 1.0,
            classes: 10,
            spacing: "linear".into(),
            per_class_min: 1,
            n_min: 100,
            n_max: 10_000,
            width: 10.0,
            seed: 1,
            batch_size: 0,
            batch_period_ms: 0,
        }
    }

    fn reason(req: &PackingRequest) -> String {
        parse_request(&req.encode(), &NodeConfig::default())
            .expect_err("rejected")
            .reason
    }

    #[test]
    fn good_request_takes_node_defaults() {
        let job = parse_request(&good().encode(), &NodeConfig::default()).expect("valid");
        assert_eq!(job.batch, 1000);
        assert_eq!(job.period, Duration::from_millis(20));
        assert_eq!(job.spec.protocol, Protocol::Potential);
        assert!(job.psd.n_particles() >= 100);
    }

    #[test]
    fn bad_fields_are_named_like_the_cli() {
        let cases: Vec<(Box<dyn Fn(&mut PackingRequest)>, &str)> = vec![
            (Box::new(|r| r.span = f64::NAN), "invalid span = NaN"),
            (Box::new(|r| r.span = 1.0), "invalid span = 1"),
            (Box::new(|r| r.a = -1.0), "invalid a = -1"),
            (Box::new(|r| r.b = f64::INFINITY), "invalid b = inf"),
            (Box::new(|r| r.classes = 0), "invalid classes = 0"),
            (Box::new(|r| r.width = 1.0), "invalid width = 1"),
            (
                Box::new(|r| r.protocol = "drop".into()),
                "invalid protocol = drop",
            ),
            (
                Box::new(|r| r.spacing = "log".into()),
                "invalid spacing = log",
            ),
            (
                Box::new(|r| r.request_id = String::new()),
                "invalid request_id",
            ),
            (Box::new(|r| r.n_max = 2_000_000), "invalid n-max = 2000000"),
            (Box::new(|r| r.batch_size = 2_000_000), "invalid batch_size"),
            (
                Box::new(|r| r.batch_period_ms = 100_000),
                "invalid batch_period_ms",
            ),
            (Box::new(|r| r.n_max = 50), "not statistically accessible"),
        ];
        for (edit, want) in cases {
            let mut r = good();
            edit(&mut r);
            let got = reason(&r);
            assert!(got.contains(want), "{got:?} should contain {want:?}");
        }
    }

    #[test]
    fn undecodable_and_oversized_payloads_are_rejected() {
        let cdr = good().encode();
        let cut =
            parse_request(&cdr[..cdr.len() - 5], &NodeConfig::default()).expect_err("truncated");
        assert_eq!(cut.request_id, "r1");
        assert!(
            cut.reason.starts_with("invalid request = "),
            "{}",
            cut.reason
        );
        let junk = parse_request(&[7u8; 40], &NodeConfig::default()).expect_err("junk");
        assert_eq!(junk.request_id, "");
        let mut big = good();
        big.request_id = "x".repeat(5000);
        let r = parse_request(&big.encode(), &NodeConfig::default()).expect_err("big");
        assert!(r.reason.starts_with("invalid payload = "), "{}", r.reason);
        assert_eq!(r.request_id, "", "an over-long id is not echoed");
    }
}
