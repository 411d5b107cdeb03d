//! Joints against closed forms: the outward direction along the tendons that end at a
//! node, where a joint moves its node, the torque it reports and its sign by action.

use tendon_core::dofs::DofVector;
use tendon_core::posture::{outward_along_tendons, Action, Joint};
use tendon_core::{ElementKind, Error, Network};

/// A toe at (3, 4) held by a tendon from the origin and by a second one from (3, 0); a
/// strut and an unrelated element elsewhere.
fn toe() -> Network<f64, 6, 6> {
    let mut net = Network::new();
    let origin = net.add_node(0.0, 0.0, true).unwrap();
    let toe = net.add_node(3.0, 4.0, true).unwrap();
    let below = net.add_node(3.0, 0.0, false).unwrap();
    let far = net.add_node(-5.0, 1.0, false).unwrap();
    net.add_element(origin, toe, 100.0, ElementKind::Tendon)
        .unwrap();
    net.add_element(below, toe, 100.0, ElementKind::Tendon)
        .unwrap();
    net.add_element(toe, far, 100.0, ElementKind::Strut)
        .unwrap();
    net.add_element(origin, far, 100.0, ElementKind::Tendon)
        .unwrap();
    net
}

#[test]
fn outward_is_the_sum_of_unit_vectors_along_the_tendons_ending_there() {
    let net = toe();
    let ends = |k: usize| {
        net.elements()
            .get(k)
            .map(|e| (e.from, e.to, e.kind() == ElementKind::Strut))
    };
    let out = outward_along_tendons(1, 4, ends, |i| net.position(i)).unwrap();
    // (3, 4)/5 from the origin plus (0, 1) from below; the strut does not count, nor does
    // the element that does not end at the toe.
    assert!(
        (out[0] - 0.6).abs() < 1e-15 && (out[1] - 1.8).abs() < 1e-15,
        "{out:?}"
    );
    // A node with only a strut ending there has no tendon direction.
    let only_strut = |k: usize| if k == 2 { ends(k) } else { None };
    assert_eq!(
        outward_along_tendons(1, 4, only_strut, |i| net.position(i)),
        None
    );
}

#[test]
fn a_joint_moves_its_node_by_arm_times_angle_and_reports_arm_times_reaction() {
    let mut net = toe();
    let dir = [0.6, 0.8]; // along the first tendon, outwards: an extensor
    let j = Joint::new(&net, 1, [3.0, 4.0], 2.0, Action::Extensor).unwrap();
    assert_eq!(j.direction, dir);
    j.place(&mut net, 0.25).unwrap();
    // 2 × 0.25 = 0.5 along (0.6, 0.8).
    let p = net.position(1);
    assert!(
        (p[0] - 3.3).abs() < 1e-15 && (p[1] - 4.4).abs() < 1e-15,
        "{p:?}"
    );
    assert!(matches!(
        j.place(&mut net, f64::NAN),
        Err(Error::NotFinite { .. })
    ));
    // Torque: arm × (reaction · direction), positive in the joint's action.
    let mut r: DofVector<f64, 6> = DofVector::filled(0.0);
    r.set_node(1, [3.0, -1.0]);
    let along = 3.0 * 0.6 - 1.0 * 0.8;
    assert!((j.torque(&r) - 2.0 * along).abs() < 1e-15);
    let flexor = Joint {
        action: Action::Flexor,
        ..j
    };
    assert!((flexor.torque(&r) + 2.0 * along).abs() < 1e-15);
}

#[test]
fn actions_have_their_model_file_names_and_a_direction_against_the_action_is_refused() {
    assert_eq!(Action::Extensor.name(), "extensor");
    assert_eq!(Action::Flexor.name(), "flexor");
    let net = toe();
    match Joint::new(&net, 1, [-3.0, -4.0], 2.0, Action::Extensor) {
        Err(Error::JointAgainstTendon { node, action, .. }) => {
            assert_eq!((node, action), (1, "extensor"))
        }
        r => panic!("{r:?}"),
    }
    assert!(Joint::new(&net, 1, [-3.0, -4.0], 2.0, Action::Flexor).is_ok());
}
