//! Request handling of an in-process node over real zenoh sessions on loopback: a bad-request
//! corpus is rejected while a good request completes, cancel, queue full.

mod common;

use std::time::{Duration, Instant};

use polypack::config::NodeConfig;
use polypack::msgs::polypack_msgs::{Cancel, RunStatus};
use polypack::msgs::RosMessage;
use polypack::transport::Topic;

fn node_config(ns: &str, extra: &str) -> NodeConfig {
    NodeConfig::parse(&common::config_text(ns, common::free_port(), None, extra)).expect("config")
}

#[test]
fn bad_requests_are_rejected_while_a_good_one_completes() {
    let config = node_config("bad_corpus", "");
    let ns = config.namespace.clone();
    let rt = common::runtime();
    let (stop, node) = common::spawn_node(&rt, config.clone());
    rt.block_on(async {
        let (z, _sub, mut rx) = common::client(&config).await;
        let good = common::small_request("good", 3000);
        common::put(&z, &ns, Topic::Request, &good.encode());

        let mut corpus: Vec<(String, Vec<u8>, &str)> = Vec::new();
        let mut add = |id: &str,
                       edit: &dyn Fn(&mut polypack::msgs::polypack_msgs::PackingRequest),
                       want: &'static str| {
            let mut r = common::small_request(id, 300);
            edit(&mut r);
            corpus.push((id.to_string(), r.encode(), want));
        };
        add("nan", &|r| r.span = f64::NAN, "invalid span = NaN");
        add("neg_a", &|r| r.a = -2.0, "invalid a = -2");
        add("neg_width", &|r| r.width = -10.0, "invalid width = -10");
        add("inf_b", &|r| r.b = f64::INFINITY, "invalid b = inf");
        add(
            "huge_n",
            &|r| r.n_max = 1_000_000_000,
            "invalid n-max = 1000000000",
        );
        add("zero_classes", &|r| r.classes = 0, "invalid classes = 0");
        add(
            "bad_protocol",
            &|r| r.protocol = "/etc/passwd".into(),
            "invalid protocol",
        );
        add("good", &|_| {}, "invalid request_id");
        let trunc = common::small_request("truncated", 300).encode();
        corpus.push((
            "truncated".into(),
            trunc[..trunc.len() / 2].to_vec(),
            "invalid request = ",
        ));
        let mut junk = vec![0u8, 1, 0, 0];
        junk.extend((0..200u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 24) as u8));
        corpus.push((String::new(), junk, "invalid request = "));
        let mut big = common::small_request("big", 300);
        big.spacing = "x".repeat(10_000);
        corpus.push(("big".into(), big.encode(), "invalid payload = "));

        for (_, bytes, _) in &corpus {
            common::put(&z, &ns, Topic::Request, bytes);
        }
        let mut rejected = std::collections::HashMap::new();
        let mut good_final = None;
        let start = Instant::now();
        while (rejected.len() < corpus.len() - 1 || good_final.is_none())
            && start.elapsed() < Duration::from_secs(60)
        {
            let Ok(Some((key, cdr))) =
                tokio::time::timeout(Duration::from_millis(200), rx.recv()).await
            else {
                continue;
            };
            if Topic::from_name(&ns, &key) != Some(Topic::Status) {
                continue;
            }
            let s = RunStatus::decode(&cdr).expect("status");
            match s.state {
                RunStatus::REJECTED => {
                    rejected
                        .entry(s.request_id.clone())
                        .or_insert_with(Vec::new)
                        .push(s.message);
                }
                RunStatus::DONE | RunStatus::FAILED | RunStatus::CANCELLED => {
                    assert_eq!(s.request_id, "good");
                    good_final = Some(s);
                }
                _ => {}
            }
        }
        let good_final = good_final.expect("the good request finished");
        assert_eq!(good_final.state, RunStatus::DONE, "{good_final:?}");
        assert_eq!(good_final.deposited, good_final.total);
        for (id, _, want) in &corpus {
            let msgs = rejected
                .get(id)
                .unwrap_or_else(|| panic!("no rejection for {id:?}: {rejected:?}"));
            assert!(
                msgs.iter().any(|m| m.contains(want)),
                "{id}: {msgs:?} lacks {want:?}"
            );
        }
    });
    stop.send(()).expect("stop");
    rt.block_on(node).expect("node ends");
}

#[test]
fn cancel_stops_a_run_within_100_ms_and_reports_the_count() {
    let config = node_config("cancel_t", "");
    let ns = config.namespace.clone();
    let rt = common::runtime();
    let (stop, node) = common::spawn_node(&rt, config.clone());
    rt.block_on(async {
        let (z, _sub, rx) = common::client(&config).await;
        let mut inbox = common::Inbox::new(rx, &ns);
        let mut long = common::small_request("long", 200_000);
        long.n_max = 1_000_000;
        long.width = 200.0;
        common::put(&z, &ns, Topic::Request, &long.encode());
        // Wait until discs are flowing.
        inbox
            .until("long", |s| s.deposited > 0, Duration::from_secs(30))
            .await;
        let sent = Instant::now();
        common::put(
            &z,
            &ns,
            Topic::Cancel,
            &Cancel {
                request_id: "long".into(),
            }
            .encode(),
        );
        let end = inbox
            .until("long", common::is_final, Duration::from_secs(10))
            .await;
        let elapsed = sent.elapsed();
        let last = end.last().expect("final");
        assert_eq!(last.state, RunStatus::CANCELLED, "{last:?}");
        assert!(
            last.deposited > 0 && last.deposited < last.total,
            "{last:?}"
        );
        assert!(
            last.message.contains(&last.deposited.to_string()),
            "{last:?}"
        );
        assert!(
            elapsed < Duration::from_millis(100),
            "cancel took {elapsed:?}"
        );
    });
    stop.send(()).expect("stop");
    rt.block_on(node).expect("node ends");
}

#[test]
fn full_queue_rejects_with_busy_and_queued_runs_complete() {
    let config = node_config("queue_t", "[limits]\nconcurrency = 1\nqueue = 1\n");
    let ns = config.namespace.clone();
    let rt = common::runtime();
    let (stop, node) = common::spawn_node(&rt, config.clone());
    rt.block_on(async {
        let (z, _sub, rx) = common::client(&config).await;
        let mut inbox = common::Inbox::new(rx, &ns);
        // The third is rejected the moment it comes: make sure its status can come back.
        common::round_trip(&z, &mut inbox, Duration::from_secs(20)).await;
        let mut first = common::small_request("first", 20_000);
        first.width = 60.0;
        common::put(&z, &ns, Topic::Request, &first.encode());
        common::put(
            &z,
            &ns,
            Topic::Request,
            &common::small_request("second", 300).encode(),
        );
        common::put(
            &z,
            &ns,
            Topic::Request,
            &common::small_request("third", 300).encode(),
        );
        let third = inbox
            .until("third", common::is_final, Duration::from_secs(30))
            .await;
        let t = third.last().expect("status");
        assert_eq!(t.state, RunStatus::REJECTED, "{third:?}");
        assert!(t.message.starts_with("busy"), "{t:?}");
        // Cancel the first so the test stays short; the queued second then runs to the end.
        common::put(
            &z,
            &ns,
            Topic::Cancel,
            &Cancel {
                request_id: "first".into(),
            }
            .encode(),
        );
        let second = inbox
            .until("second", common::is_final, Duration::from_secs(30))
            .await;
        assert_eq!(
            second.first().map(|s| s.state),
            Some(RunStatus::QUEUED),
            "{second:?}"
        );
        assert_eq!(
            second.last().map(|s| s.state),
            Some(RunStatus::DONE),
            "{second:?}"
        );
    });
    stop.send(()).expect("stop");
    rt.block_on(node).expect("node ends");
}
