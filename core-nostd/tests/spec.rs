//! The model description (`tendon_core::spec`): what `ModelSpec::build` makes of each law,
//! the parameter table, the unit conversions (closed forms), the solver tolerance floor,
//! and the typed errors for muscle-only calls on other elements.

use tendon_core::network::{ElementKind, Law as NetLaw, Network};
use tendon_core::posture::{Action, Joint};
use tendon_core::spec::{
    ElementSpec, JointSpec, Law, ModelSpec, NodeSpec, Parameter, Quantity, SolverSpec, Units,
};
use tendon_core::Error;

const NODES: [NodeSpec; 3] = [
    NodeSpec {
        x: 0.0,
        y: -5.0,
        fixed: true,
    },
    NodeSpec {
        x: 0.0,
        y: 0.0,
        fixed: false,
    },
    NodeSpec {
        x: 3.0,
        y: 4.0,
        fixed: true,
    },
];

fn elements() -> [ElementSpec; 2] {
    [
        ElementSpec {
            from: 0,
            to: 1,
            law: Law::Thelen2003Muscle {
                max_isometric_force: 100.0,
                optimal_fiber_length: 4.0,
                pennation_angle_at_optimal: 0.0,
                activation: 0.5,
                tendon_slack_length: None,
            },
        },
        ElementSpec {
            from: 1,
            to: 2,
            law: Law::Strut {
                stiffness: 5000.0,
                slack_length: 5.0,
            },
        },
    ]
}

fn spec(elements: &[ElementSpec]) -> ModelSpec<'_> {
    ModelSpec {
        nodes: &NODES,
        elements,
        loads: &[],
        joints: &[],
        units: Units { length_m: 0.01 },
        solver: SolverSpec::default(),
    }
}

#[test]
fn build_gives_each_law_its_element() {
    let els = elements();
    let mut net = Network::<f64, 4, 4>::new();
    spec(&els).build(&mut net, &mut []).unwrap();
    let e = net.elements();
    assert_eq!(e[0].kind(), ElementKind::Muscle);
    assert!(
        matches!(e[0].law, NetLaw::Thelen2003Muscle { activation, with_tendon: false, .. } if activation == 0.5)
    );
    assert_eq!(
        (e[1].kind(), e[1].stiffness(), e[1].slack_length),
        (ElementKind::Strut, 5000.0, 5.0)
    );
    // Building again replaces the network rather than adding to it.
    spec(&els).build(&mut net, &mut []).unwrap();
    assert_eq!(net.elements().len(), 2);
}

#[test]
fn too_few_joint_slots_are_refused_by_count() {
    let joints = [JointSpec {
        node: 2,
        moment_arm: 1.0,
        direction: [0.6, 0.8],
        action: Action::Extensor,
    }];
    let mut els = elements();
    els[1].law = Law::Tendon {
        stiffness: 300.0,
        slack_length: 5.0,
    };
    let s = ModelSpec {
        joints: &joints,
        ..spec(&els)
    };
    let mut net = Network::<f64, 4, 4>::new();
    let mut none: [Option<Joint<f64>>; 0] = [];
    assert_eq!(
        s.build(&mut net, &mut none),
        Err(Error::CapacityExceeded {
            field: "joints",
            count: 1,
            capacity: 0
        })
    );
    let mut one = [None];
    assert_eq!(s.build(&mut net, &mut one).unwrap().joints, 1);
    assert!(one[0].is_some());
}

#[test]
fn parameters_are_those_of_the_law() {
    let mut strut = Law::Strut {
        stiffness: 5000.0,
        slack_length: 5.0,
    };
    assert_eq!(
        strut.parameters(),
        &[Parameter::Stiffness, Parameter::SlackLength]
    );
    assert_eq!(strut.parameter(Parameter::Stiffness), Some(5000.0));
    assert_eq!(strut.parameter(Parameter::Activation), None);
    assert!(strut.set_parameter(Parameter::SlackLength, 4.0));
    assert!(!strut.set_parameter(Parameter::MaxIsometricForce, 1.0));
    assert_eq!(
        strut,
        Law::Strut {
            stiffness: 5000.0,
            slack_length: 4.0
        }
    );
    for law in elements().map(|e| e.law) {
        for &p in law.parameters() {
            assert!(law.parameter(p).is_some(), "{law:?} lists {p:?}");
        }
    }
}

#[test]
fn units_convert_by_the_length_unit_both_ways() {
    // 1 model unit = 1 cm: 5 units = 0.05 m; 300 N/unit = 30 000 N/m; 2 N·unit = 0.02 N·m.
    let u = Units { length_m: 0.01 };
    assert!((u.to_si(Quantity::Length, 5.0f64) - 0.05).abs() < 1e-17);
    assert!((u.to_si(Quantity::Stiffness, 300.0f64) - 30_000.0).abs() < 1e-9);
    assert!((u.to_si(Quantity::Torque, 2.0f64) - 0.02).abs() < 1e-17);
    assert_eq!(u.to_si(Quantity::Force, 7.0f64), 7.0);
    for q in [
        Quantity::Length,
        Quantity::Stiffness,
        Quantity::Torque,
        Quantity::Force,
    ] {
        let back = u.from_si(q, u.to_si(q, 3.0f64));
        assert!((back - 3.0).abs() < 1e-15, "{q:?}");
    }
}

#[test]
fn a_tolerance_below_the_rounding_floor_is_raised_to_it() {
    let s = SolverSpec {
        max_iterations: 7,
        relative_tolerance: Some(1e-12),
    };
    assert_eq!(s.settings::<f64>().relative_tolerance, 1e-12);
    assert_eq!(s.settings::<f32>().relative_tolerance, 100.0 * f32::EPSILON);
    assert_eq!(s.settings::<f32>().max_iterations, 7);
    let none = SolverSpec {
        relative_tolerance: None,
        ..s
    };
    assert_eq!(none.settings::<f64>().relative_tolerance, 1e-11);
}

#[test]
fn muscle_calls_on_other_elements_say_so() {
    let els = elements();
    let mut net = Network::<f64, 4, 4>::new();
    spec(&els).build(&mut net, &mut []).unwrap();
    assert_eq!(
        net.set_activation(1, 0.3),
        Err(Error::NotAMuscle { element: 1 })
    );
    assert!(Error::NotAMuscle { element: 1 }
        .to_string()
        .contains("element 1 is not a muscle"));
    assert_eq!(
        net.add_element(0, 2, 1.0, ElementKind::Muscle),
        Err(Error::LinearMuscle)
    );
}

#[test]
fn fes_inputs_convert_from_si_once() {
    use tendon_core::muscle::fes::{FesModel, Stimulation};
    // 8 mA, 300 µs, 40 Hz given in SI.
    let s = Stimulation::from_si(0.008f64, 300e-6, 40.0);
    assert!((s.amplitude - 8.0).abs() < 1e-12 && (s.pulse_width - 300.0).abs() < 1e-9);
    assert_eq!(s.frequency, 40.0);
    // 250 nC and 3000 nC are 2.5e-7 C and 3e-6 C, both ways.
    let mut f = FesModel::<f64>::default();
    let (th, sat) = f.charges_si();
    assert!((th - 2.5e-7).abs() < 1e-20 && (sat - 3e-6).abs() < 1e-19);
    f.set_charges_si(1e-7, 2e-6);
    assert!(
        (f.threshold_charge - 100.0).abs() < 1e-9 && (f.saturation_charge - 2000.0).abs() < 1e-9
    );
}

#[test]
fn each_quantity_names_its_si_unit_as_fmi_spells_it() {
    assert_eq!(Quantity::Length.si_unit(), Some("m"));
    assert_eq!(Quantity::Stiffness.si_unit(), Some("N/m"));
    assert_eq!(Quantity::Torque.si_unit(), Some("N.m"));
    assert_eq!(Quantity::Force.si_unit(), Some("N"));
    assert_eq!(Quantity::Fraction.si_unit(), None);
    assert_eq!(Parameter::Stiffness.quantity(), Quantity::Stiffness);
    assert_eq!(Parameter::OptimalFiberLength.quantity(), Quantity::Length);
    assert_eq!(Parameter::Activation.quantity(), Quantity::Fraction);
    assert_eq!(Parameter::MaxIsometricForce.quantity(), Quantity::Force);
}
