//! modelDescription.xml for FMI 2.0 and FMI 3.0, generated from the runtime's variable
//! table so that value references, types and start values always match the library.

use crate::instance::LOG_CATEGORIES;
use crate::variables::{token, Causality, Source, Type, Variable};

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

fn num(x: f64) -> String {
    format!("{x:?}")
}

/// A variable's `min` and `max` attributes (integers written as integers, as the schemas'
/// `xs:int` requires).
fn bounds(v: &Variable) -> String {
    let value = |x: f64| {
        if v.ty == Type::Integer {
            (x as i64).to_string()
        } else {
            num(x)
        }
    };
    let mut a = String::new();
    if let Some(m) = v.min {
        a += &format!(" min=\"{}\"", value(m));
    }
    if let Some(m) = v.max {
        a += &format!(" max=\"{}\"", value(m));
    }
    a
}

/// A unit: its name, its base-unit exponents, and its display units with their factors.
type Unit = (&'static str, &'static str, &'static [(&'static str, f64)]);

const UNITS: [Unit; 9] = [
    ("s", "s=\"1\"", &[("us", 1e6), ("ms", 1e3)]),
    ("rad", "rad=\"1\"", &[("deg", 57.295_779_513_082_32)]),
    ("m", "m=\"1\"", &[("mm", 1e3)]),
    ("N", "kg=\"1\" m=\"1\" s=\"-2\"", &[]),
    ("N.m", "kg=\"1\" m=\"2\" s=\"-2\"", &[("N.mm", 1e3)]),
    ("N/m", "kg=\"1\" s=\"-2\"", &[]),
    ("A", "A=\"1\"", &[("mA", 1e3)]),
    ("Hz", "s=\"-1\"", &[]),
    ("C", "s=\"1\" A=\"1\"", &[("nC", 1e9)]),
];

fn unit_definitions() -> String {
    let mut x = String::from("  <UnitDefinitions>\n");
    for (name, base, display) in UNITS {
        x += &format!(
            "    <Unit name=\"{}\">\n      <BaseUnit {base}/>\n",
            esc(name)
        );
        for (d, f) in display {
            x += &format!(
                "      <DisplayUnit name=\"{}\" factor=\"{}\"/>\n",
                esc(d),
                num(*f)
            );
        }
        x += "    </Unit>\n";
    }
    x + "  </UnitDefinitions>\n"
}

/// FMI 3 type definitions: one `Float64Type` per (unit, display unit) the variables use,
/// named after its quantity; variables refer to it by `declaredType`.
fn quantity(unit: &str, display: Option<&str>) -> &'static str {
    match (unit, display) {
        ("s", Some("us")) => "PulseWidth",
        ("s", _) => "Time",
        ("rad", _) => "Angle",
        ("m", _) => "Length",
        ("N", _) => "Force",
        ("N.m", _) => "Torque",
        ("N/m", _) => "Stiffness",
        ("A", _) => "Current",
        ("Hz", _) => "Frequency",
        ("C", _) => "Charge",
        _ => "Quantity",
    }
}

fn type_definitions(vars: &[Variable]) -> String {
    let mut seen: Vec<(&str, Option<&str>)> = Vec::new();
    for v in vars {
        if let Some(u) = v.unit {
            if !seen.contains(&(u, v.display_unit)) {
                seen.push((u, v.display_unit));
            }
        }
    }
    let mut x = String::from("  <TypeDefinitions>\n");
    for (u, d) in seen {
        let q = quantity(u, d);
        x += &format!(
            "    <Float64Type name=\"{q}\" quantity=\"{q}\" unit=\"{}\"{}/>\n",
            esc(u),
            d.map(|d| format!(" displayUnit=\"{}\"", esc(d)))
                .unwrap_or_default()
        );
    }
    x + "  </TypeDefinitions>\n"
}

fn log_categories() -> String {
    let mut x = String::from("  <LogCategories>\n");
    for (n, d) in LOG_CATEGORIES {
        x += &format!("    <Category name=\"{n}\" description=\"{}\"/>\n", esc(d));
    }
    x + "  </LogCategories>\n"
}

fn feedthrough(vars: &[Variable]) -> Vec<&Variable> {
    vars.iter()
        .filter(|v| {
            matches!(
                v.source,
                Source::JointAngle(_) | Source::EndpointPosition(..)
            )
        })
        .collect()
}

/// Outputs that respond to the posture at the same instant (all but activations).
fn depends_on_posture(v: &Variable) -> bool {
    !matches!(v.source, Source::Activation(_))
}

/// (causality, variability, initial) of a variable, the same in both FMI versions.
fn attributes(v: &Variable) -> (&'static str, &'static str, Option<&'static str>) {
    match (v.causality, v.ty) {
        (Causality::Independent, _) => ("independent", "continuous", None),
        (Causality::Parameter, _) => ("parameter", "fixed", Some("exact")),
        (Causality::Input, Type::Real) => ("input", "continuous", None),
        (Causality::Input, _) => ("input", "discrete", None),
        (Causality::Output, Type::Real) => ("output", "continuous", Some("calculated")),
        (Causality::Output, _) => ("output", "discrete", Some("calculated")),
    }
}

const DESCRIPTION: &str = "One muscle driving several tendons (tendon-transfer networks, passive differential mechanisms): Thelen 2003 muscle, tendon network equilibrium, activation dynamics and FES";

/// What names an FMU: its `modelIdentifier` (the binary's file name and the FMU's, a C
/// identifier) and its `modelName` (the model file it was packaged from).
#[derive(Clone, Copy, Debug)]
pub struct Identity<'a> {
    /// `modelIdentifier`: `binaries/<platform>/<model_identifier>.so|.dll|.dylib`.
    pub model_identifier: &'a str,
    /// `modelName`.
    pub model_name: &'a str,
}

/// Whether `id` can be a `modelIdentifier`: a C identifier (FMI 2.0 §2.2.1, FMI 3.0
/// §2.4.1), since it names the binary and, in source FMUs, prefixes the functions.
pub fn is_model_identifier(id: &str) -> bool {
    let mut chars = id.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// The attributes both versions share on `fmiModelDescription`: names, the token (under
/// the version's attribute name), the description, the package's version and licence, and
/// who made it.
fn header_attributes(vars: &[Variable], id: Identity, token_attribute: &str) -> String {
    format!(
        "modelName=\"{}\" {token_attribute}=\"{}\" description=\"{}\" version=\"{}\" author=\"{}\" license=\"{}\" copyright=\"{}\" generationTool=\"tendon {}\" variableNamingConvention=\"structured\"",
        esc(id.model_name),
        token(vars),
        esc(DESCRIPTION),
        env!("CARGO_PKG_VERSION"),
        esc(AUTHOR),
        esc(env!("CARGO_PKG_LICENSE")),
        esc(COPYRIGHT),
        env!("CARGO_PKG_VERSION"),
    )
}

const AUTHOR: &str = "the tendon project";
const COPYRIGHT: &str = "Copyright the tendon project contributors; licensed MIT OR Apache-2.0";

/// FMI 2.0 modelDescription.xml.
pub fn fmi2(vars: &[Variable], id: Identity) -> String {
    let mut x = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"2.0\" {} numberOfEventIndicators=\"0\">\n",
        header_attributes(vars, id, "guid")
    );
    x += &format!(
        "  <CoSimulation modelIdentifier=\"{}\" ",
        esc(id.model_identifier)
    );
    x += "canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" providesDirectionalDerivative=\"false\"/>\n";
    x += &unit_definitions();
    x += &log_categories();
    x += "  <DefaultExperiment startTime=\"0.0\" stopTime=\"1.0\" stepSize=\"0.001\"/>\n  <ModelVariables>\n";
    for v in vars {
        let (causality, variability, initial) = attributes(v);
        x += &format!(
            "    <!-- {} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{causality}\" variability=\"{variability}\"{}>\n",
            v.vr + 1,
            esc(&v.name),
            v.vr,
            esc(&v.description),
            initial.map(|i| format!(" initial=\"{i}\"")).unwrap_or_default()
        );
        let has_start = matches!(v.causality, Causality::Parameter | Causality::Input);
        let attrs = |with_units: bool| {
            let mut a = String::new();
            if has_start {
                a += &match v.ty {
                    Type::Boolean => format!(" start=\"{}\"", v.start != 0.0),
                    Type::Integer => format!(" start=\"{}\"", v.start as i64),
                    Type::String => format!(" start=\"{}\"", esc(&v.start_text)),
                    Type::Real => format!(" start=\"{}\"", num(v.start)),
                };
            }
            if with_units {
                if let Some(u) = v.unit {
                    a += &format!(" unit=\"{}\"", esc(u));
                }
                if let Some(d) = v.display_unit {
                    a += &format!(" displayUnit=\"{}\"", esc(d));
                }
            }
            a += &bounds(v);
            a
        };
        x += &match v.ty {
            Type::Real => format!("      <Real{}/>\n", attrs(true)),
            Type::Integer => format!("      <Integer{}/>\n", attrs(false)),
            Type::Boolean => format!("      <Boolean{}/>\n", attrs(false)),
            Type::String => format!("      <String{}/>\n", attrs(false)),
        };
        x += "    </ScalarVariable>\n";
    }
    x += "  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n";
    let inputs = feedthrough(vars);
    let dep = |v: &Variable| {
        if depends_on_posture(v) && !inputs.is_empty() {
            let idx: Vec<String> = inputs.iter().map(|i| (i.vr + 1).to_string()).collect();
            format!(
                " dependencies=\"{}\" dependenciesKind=\"{}\"",
                idx.join(" "),
                vec!["dependent"; idx.len()].join(" ")
            )
        } else {
            " dependencies=\"\"".to_string()
        }
    };
    for v in vars.iter().filter(|v| v.causality == Causality::Output) {
        x += &format!("      <Unknown index=\"{}\"{}/>\n", v.vr + 1, dep(v));
    }
    x += "    </Outputs>\n    <InitialUnknowns>\n";
    for v in vars.iter().filter(|v| v.causality == Causality::Output) {
        x += &format!("      <Unknown index=\"{}\"/>\n", v.vr + 1);
    }
    x += "    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n";
    x
}

/// FMI 3.0 modelDescription.xml.
pub fn fmi3(vars: &[Variable], id: Identity) -> String {
    let mut x = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"3.0\" {}>\n",
        header_attributes(vars, id, "instantiationToken")
    );
    x += &format!(
        "  <CoSimulation modelIdentifier=\"{}\" ",
        esc(id.model_identifier)
    );
    x += "canHandleVariableCommunicationStepSize=\"true\" canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\" providesDirectionalDerivatives=\"false\" providesAdjointDerivatives=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" hasEventMode=\"false\" providesIntermediateUpdate=\"false\" canReturnEarlyAfterIntermediateUpdate=\"false\" maxOutputDerivativeOrder=\"0\"/>\n";
    x += &unit_definitions();
    x += &type_definitions(vars);
    x += &log_categories();
    x += "  <DefaultExperiment startTime=\"0.0\" stopTime=\"1.0\" stepSize=\"0.001\"/>\n  <ModelVariables>\n";
    for v in vars {
        let tag = match v.ty {
            Type::Real => "Float64",
            Type::Integer => "Int32",
            Type::Boolean => "Boolean",
            Type::String => "String",
        };
        let (causality, variability, initial) = attributes(v);
        let mut a = format!(
            "    <{tag} name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{causality}\" variability=\"{variability}\"{}",
            esc(&v.name),
            v.vr,
            esc(&v.description),
            initial.map(|i| format!(" initial=\"{i}\"")).unwrap_or_default()
        );
        let has_start = matches!(v.causality, Causality::Parameter | Causality::Input);
        if has_start {
            a += &match v.ty {
                Type::Boolean => format!(" start=\"{}\"", v.start != 0.0),
                Type::Integer => format!(" start=\"{}\"", v.start as i64),
                Type::Real => format!(" start=\"{}\"", num(v.start)),
                Type::String => String::new(),
            };
        }
        if let (Type::Real, Some(u)) = (v.ty, v.unit) {
            a += &format!(" declaredType=\"{}\"", quantity(u, v.display_unit));
        }
        a += &bounds(v);
        if v.ty == Type::String {
            x += &format!(
                "{a}>\n      <Start value=\"{}\"/>\n    </String>\n",
                esc(&v.start_text)
            );
        } else {
            x += &format!("{a}/>\n");
        }
    }
    x += "  </ModelVariables>\n  <ModelStructure>\n";
    let inputs = feedthrough(vars);
    for v in vars.iter().filter(|v| v.causality == Causality::Output) {
        if depends_on_posture(v) && !inputs.is_empty() {
            let idx: Vec<String> = inputs.iter().map(|i| i.vr.to_string()).collect();
            x += &format!(
                "    <Output valueReference=\"{}\" dependencies=\"{}\" dependenciesKind=\"{}\"/>\n",
                v.vr,
                idx.join(" "),
                vec!["dependent"; idx.len()].join(" ")
            );
        } else {
            x += &format!(
                "    <Output valueReference=\"{}\" dependencies=\"\"/>\n",
                v.vr
            );
        }
    }
    for v in vars.iter().filter(|v| v.causality == Causality::Output) {
        x += &format!("    <InitialUnknown valueReference=\"{}\"/>\n", v.vr);
    }
    x += "  </ModelStructure>\n</fmiModelDescription>\n";
    x
}
