//! The generated message types against hand-computed CDR bytes, round trips, hostile input
//! and the MCAP schema text.

use polypack::geometry::{self, Support};
use polypack::msgs::foxglove_msgs::{
    Color, CylinderPrimitive, LinePrimitive, ModelPrimitive, SceneEntity, SceneUpdate,
};
use polypack::msgs::geometry_msgs::{Point, Pose, Quaternion, Vector3};
use polypack::msgs::polypack_msgs::{Descriptors, Particle, ParticleBatch, RunStatus};
use polypack::msgs::{CdrError, RosMessage};
use proptest::prelude::*;

fn known_particle() -> Particle {
    Particle {
        id: 7,
        x: 1.5,
        y: 0.5,
        diameter: 1.0,
        support_a: Particle::SUPPORT_FLOOR,
        support_b: 3,
    }
}

/// The particle's 48 bytes after the header, starting at an offset that is a multiple of 8.
fn known_particle_body() -> Vec<u8> {
    let mut b = vec![7, 0, 0, 0]; // id u32
    b.extend([0; 4]); // padding to 8 for x
    b.extend([0, 0, 0, 0, 0, 0, 0xF8, 0x3F]); // x = 1.5
    b.extend([0, 0, 0, 0, 0, 0, 0xE0, 0x3F]); // y = 0.5
    b.extend([0, 0, 0, 0, 0, 0, 0xF0, 0x3F]); // diameter = 1.0
    b.extend([0xFF; 8]); // support_a = -1
    b.extend([3, 0, 0, 0, 0, 0, 0, 0]); // support_b = 3
    b
}

#[test]
fn particle_bytes_are_pinned() {
    let mut expected = vec![0x00, 0x01, 0x00, 0x00];
    expected.extend(known_particle_body());
    assert_eq!(expected.len(), 52);
    assert_eq!(known_particle().encode(), expected);
    assert_eq!(Particle::decode(&expected), Ok(known_particle()));
}

#[test]
fn particle_batch_bytes_are_pinned() {
    let batch = ParticleBatch {
        request_id: "ab".into(),
        sequence: 2,
        first_id: 5,
        particles: vec![known_particle()],
    };
    let mut expected = vec![0x00, 0x01, 0x00, 0x00];
    expected.extend([3, 0, 0, 0, b'a', b'b', 0]); // string: length with NUL, bytes, NUL (to 7)
    expected.push(0); // padding to 8
    expected.extend([2, 0, 0, 0, 0, 0, 0, 0]); // sequence u64 (8..16)
    expected.extend([5, 0, 0, 0]); // first_id u32 (16..20)
    expected.extend([1, 0, 0, 0]); // particle count (20..24)
    expected.extend(known_particle_body()); // 24 is a multiple of 8: no extra padding
    assert_eq!(expected.len(), 4 + 72);
    assert_eq!(batch.encode(), expected);
    assert_eq!(ParticleBatch::decode(&expected), Ok(batch));
}

/// A cylinder from its 16 `float64` fields in CDR order.
fn cylinder(v: [f64; 16]) -> CylinderPrimitive {
    CylinderPrimitive {
        pose: Pose {
            position: Point {
                x: v[0],
                y: v[1],
                z: v[2],
            },
            orientation: Quaternion {
                x: v[3],
                y: v[4],
                z: v[5],
                w: v[6],
            },
        },
        size: Vector3 {
            x: v[7],
            y: v[8],
            z: v[9],
        },
        bottom_scale: v[10],
        top_scale: v[11],
        color: Color {
            r: v[12],
            g: v[13],
            b: v[14],
            a: v[15],
        },
    }
}

/// The generated writer of an all-`float64` message aligns once and writes the fields back to
/// back: here the cylinder's sequence count ends at 4 mod 8, so 4 bytes of padding come first.
#[test]
fn cylinder_bytes_are_pinned_after_padding() {
    let values: [f64; 16] = std::array::from_fn(|i| i as f64 + 0.5);
    let entity = SceneEntity {
        frame_id: "abcde".into(),
        cylinders: vec![cylinder(values)],
        ..Default::default()
    };
    let mut expected = vec![0x00, 0x01, 0x00, 0x00];
    expected.extend([0; 8]); // timestamp: sec, nanosec (0..8)
    expected.extend([6, 0, 0, 0]); // frame_id: length with NUL (8..12)
    expected.extend(b"abcde\0"); // (12..18)
    expected.extend([0; 2]); // padding to 20
    expected.extend([1, 0, 0, 0, 0]); // id "" (20..25)
    expected.extend([0; 3]); // padding to 28
    expected.extend([0; 8]); // lifetime (28..36)
    expected.push(0); // frame_locked (36)
    expected.extend([0; 3]); // padding to 40
    expected.extend([0; 16]); // metadata, arrows, cubes, spheres: empty (40..56)
    expected.extend([1, 0, 0, 0]); // one cylinder (56..60)
    expected.extend([0; 4]); // padding to 64
    for v in values {
        expected.extend(v.to_le_bytes()); // (64..192)
    }
    expected.extend([0; 16]); // lines, triangles, texts, models: empty (192..208)
    assert_eq!(entity.encode(), expected);
    assert_eq!(SceneEntity::decode(&expected), Ok(entity));
}

#[test]
fn type_names_and_constants() {
    assert_eq!(Particle::ROS_TYPE_NAME, "polypack_msgs/msg/Particle");
    assert_eq!(
        Particle::DDS_TYPE_NAME,
        "polypack_msgs::msg::dds_::Particle_"
    );
    assert_eq!(
        SceneUpdate::DDS_TYPE_NAME,
        "foxglove_msgs::msg::dds_::SceneUpdate_"
    );
    assert_eq!(RunStatus::DONE, 3);
    assert_eq!(RunStatus::FAILED, 6);
    assert_eq!(Particle::SUPPORT_NONE, -2);
    assert_eq!(LinePrimitive::LINE_LIST, 2);
}

#[test]
fn schema_text_appends_each_dependency_once() {
    let sep = format!("\n{}\nMSG: ", "=".repeat(80));
    let read = |p: &str| {
        let path = format!("{}/msgs/{p}", env!("CARGO_MANIFEST_DIR"));
        std::fs::read_to_string(path)
            .unwrap()
            .trim_end()
            .to_string()
    };
    assert_eq!(
        ParticleBatch::MSG_DEFINITION,
        format!(
            "{}{sep}polypack_msgs/Particle\n{}",
            read("polypack_msgs/msg/ParticleBatch.msg"),
            read("polypack_msgs/msg/Particle.msg")
        )
    );
    assert!(!Particle::MSG_DEFINITION.contains("MSG: "));
    let scene = SceneUpdate::MSG_DEFINITION;
    assert!(scene.starts_with(&read("foxglove_msgs/msg/SceneUpdate.msg")));
    let deps = [
        "foxglove_msgs/SceneEntityDeletion",
        "builtin_interfaces/Time",
        "foxglove_msgs/SceneEntity",
        "builtin_interfaces/Duration",
        "foxglove_msgs/KeyValuePair",
        "foxglove_msgs/ArrowPrimitive",
        "geometry_msgs/Pose",
        "geometry_msgs/Point",
        "geometry_msgs/Quaternion",
        "foxglove_msgs/Color",
        "foxglove_msgs/CubePrimitive",
        "geometry_msgs/Vector3",
        "foxglove_msgs/SpherePrimitive",
        "foxglove_msgs/CylinderPrimitive",
        "foxglove_msgs/LinePrimitive",
        "foxglove_msgs/TriangleListPrimitive",
        "foxglove_msgs/TextPrimitive",
        "foxglove_msgs/ModelPrimitive",
    ];
    assert_eq!(scene.matches(&sep).count(), deps.len());
    for d in deps {
        assert_eq!(scene.matches(&format!("{sep}{d}\n")).count(), 1, "{d}");
    }
    let cyl = read("foxglove_msgs/msg/CylinderPrimitive.msg");
    assert!(scene.contains(&format!("{sep}foxglove_msgs/CylinderPrimitive\n{cyl}")));
}

#[test]
fn hostile_payloads_are_errors() {
    assert!(matches!(
        Particle::decode(&[0, 1, 0]),
        Err(CdrError::Encapsulation(_))
    ));
    // Big-endian encapsulation is refused.
    let mut be = known_particle().encode();
    be[1] = 0;
    assert!(matches!(
        Particle::decode(&be),
        Err(CdrError::Encapsulation(_))
    ));
    // A count of 2^32 - 1 particles in a short payload is refused before any allocation.
    let mut huge = vec![0, 1, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0];
    huge.extend([0; 8]); // sequence
    huge.extend([0; 4]); // first_id
    huge.extend([0xFF; 4]); // count
    assert!(matches!(
        ParticleBatch::decode(&huge),
        Err(CdrError::SequenceTooLong {
            count: u32::MAX,
            ..
        })
    ));
    // A bool byte of 2.
    let line = LinePrimitive::default().encode();
    let mut bad = line.clone();
    // type u8 (0), pose 7 f64 at 8..64, thickness at 64..72, scale_invariant at 72.
    bad[4 + 72] = 2;
    assert!(matches!(
        LinePrimitive::decode(&bad),
        Err(CdrError::Bool {
            offset: 72,
            value: 2
        })
    ));
    // A string without its NUL, and one that is not UTF-8.
    let status = RunStatus {
        request_id: "r".into(),
        ..Default::default()
    };
    let mut no_nul = status.encode();
    no_nul[9] = b'x';
    assert!(RunStatus::decode(&no_nul).is_err());
    let mut not_utf8 = status.encode();
    not_utf8[8] = 0xFF;
    assert!(RunStatus::decode(&not_utf8).is_err());
    // More than the 3 bytes of RTPS padding after the message.
    let mut long = known_particle().encode();
    long.extend([0; 4]);
    assert_eq!(Particle::decode(&long), Err(CdrError::TrailingBytes(4)));
    long.truncate(long.len() - 1);
    assert_eq!(Particle::decode(&long), Ok(known_particle()));
}

#[test]
fn geometry_particle_round_trips_through_the_message() {
    let p = geometry::Particle {
        id: 9,
        x: 0.25,
        y: 2.0,
        diameter: 0.5,
        supports: [Some(Support::Disc(4)), Some(Support::Floor)],
    };
    let m = Particle::from(&p);
    assert_eq!((m.support_a, m.support_b), (4, Particle::SUPPORT_FLOOR));
    assert_eq!(geometry::Particle::try_from(&m), Ok(p));
    let single = geometry::Particle {
        supports: [Some(Support::Floor), None],
        ..p
    };
    let m = Particle::from(&single);
    assert_eq!(m.support_b, Particle::SUPPORT_NONE);
    assert_eq!(geometry::Particle::try_from(&m), Ok(single));
    let bad = Particle { support_b: -3, ..m };
    let e = geometry::Particle::try_from(&bad).unwrap_err();
    assert_eq!(e.name, "support_b");
}

fn particle() -> impl Strategy<Value = Particle> {
    (
        any::<u32>(),
        -1e9..1e9f64,
        -1e9..1e9f64,
        0.0..1e3f64,
        any::<i64>(),
        any::<i64>(),
    )
        .prop_map(|(id, x, y, diameter, support_a, support_b)| Particle {
            id,
            x,
            y,
            diameter,
            support_a,
            support_b,
        })
}

fn batch() -> impl Strategy<Value = ParticleBatch> {
    (
        ".{0,12}",
        any::<u64>(),
        any::<u32>(),
        prop::collection::vec(particle(), 0..20),
    )
        .prop_map(
            |(request_id, sequence, first_id, particles)| ParticleBatch {
                request_id,
                sequence,
                first_id,
                particles,
            },
        )
}

fn descriptors() -> impl Strategy<Value = Descriptors> {
    (
        ".{0,8}",
        prop::collection::vec(-1e3..1e3f64, 11),
        any::<u64>(),
        any::<u64>(),
        prop::collection::vec(any::<u32>(), 0..6),
        prop::collection::vec(0.0..1.0f64, 0..6),
        prop::collection::vec(0.0..180.0f64, 0..6),
    )
        .prop_map(
            |(request_id, s, n_contacts, n_particles, k, pk, th)| Descriptors {
                request_id,
                window_y0: s[0],
                window_y1: s[1],
                solid_fraction: s[2],
                coordination: s[3],
                anisotropy: s[4],
                anisotropy_half: s[5],
                psi4: s[6],
                psi6: s[7],
                contact_distance_ratio: s[8],
                n_contacts,
                c_u_analytic: s[9],
                c_u_sample: s[10],
                n_particles,
                p_k_k: k,
                p_k: pk.clone(),
                p_theta_deg: th,
                p_theta: pk,
            },
        )
}

fn line() -> impl Strategy<Value = LinePrimitive> {
    (
        any::<u8>(),
        any::<bool>(),
        prop::collection::vec((-1e3..1e3f64, -1e3..1e3f64), 0..5),
        prop::collection::vec(any::<u32>(), 0..5),
    )
        .prop_map(|(t, scale_invariant, pts, indices)| LinePrimitive {
            r#type: t,
            scale_invariant,
            points: pts
                .into_iter()
                .map(|(x, y)| Point { x, y, z: 0.0 })
                .collect(),
            indices,
            ..Default::default()
        })
}

fn entity() -> impl Strategy<Value = SceneEntity> {
    (
        ".{0,9}",
        prop::collection::vec(prop::array::uniform16(-1e3..1e3f64), 0..4),
    )
        .prop_map(|(frame_id, cylinders)| SceneEntity {
            frame_id,
            cylinders: cylinders.into_iter().map(cylinder).collect(),
            ..Default::default()
        })
}

fn round_trip<M: RosMessage + PartialEq + std::fmt::Debug>(m: &M) {
    let bytes = m.encode();
    assert_eq!(M::decode(&bytes).as_ref(), Ok(m));
    for cut in 0..bytes.len() {
        assert!(
            M::decode(&bytes[..cut]).is_err(),
            "prefix of {cut} bytes decoded"
        );
    }
}

proptest! {
    #[test]
    fn particle_round_trips(p in particle()) { round_trip(&p); }

    #[test]
    fn batch_round_trips(b in batch()) { round_trip(&b); }

    #[test]
    fn descriptors_round_trip(d in descriptors()) { round_trip(&d); }

    #[test]
    fn entity_round_trips(e in entity()) { round_trip(&e); }

    #[test]
    fn line_round_trips(l in line()) { round_trip(&l); }

    #[test]
    fn model_bytes_round_trip(data in prop::collection::vec(any::<u8>(), 0..40), url in ".{0,10}") {
        round_trip(&ModelPrimitive { data, url, ..Default::default() });
    }

    #[test]
    fn random_bytes_never_panic(body in prop::collection::vec(any::<u8>(), 0..300)) {
        let mut bytes = vec![0, 1, 0, 0];
        bytes.extend(&body);
        let _ = ParticleBatch::decode(&bytes);
        let _ = SceneUpdate::decode(&bytes);
        let _ = Descriptors::decode(&bytes);
        let _ = RunStatus::decode(&bytes);
        let _ = ParticleBatch::decode(&body);
    }

    #[test]
    fn corrupted_batches_never_panic(b in batch(), at in any::<prop::sample::Index>(), v in any::<u8>()) {
        let mut bytes = b.encode();
        let i = at.index(bytes.len());
        bytes[i] = v;
        let _ = ParticleBatch::decode(&bytes);
    }
}
