//! The shared library exports every function of the FMI 2.0 and FMI 3.0 APIs (names as
//! in the standards' `fmi2Functions.h` / `fmi3Functions.h`), so importers that resolve
//! all of them load it; read with `nm -D` from the release build `cargo xtask fmu` uses.

use std::process::Command;

const FMI2: &str = "GetTypesPlatform GetVersion SetDebugLogging Instantiate FreeInstance SetupExperiment \
EnterInitializationMode ExitInitializationMode Terminate Reset GetReal GetInteger GetBoolean GetString SetReal \
SetInteger SetBoolean SetString GetFMUstate SetFMUstate FreeFMUstate SerializedFMUstateSize SerializeFMUstate \
DeSerializeFMUstate GetDirectionalDerivative EnterEventMode NewDiscreteStates EnterContinuousTimeMode \
CompletedIntegratorStep SetTime SetContinuousStates GetDerivatives GetEventIndicators GetContinuousStates \
GetNominalsOfContinuousStates SetRealInputDerivatives GetRealOutputDerivatives DoStep CancelStep GetStatus \
GetRealStatus GetIntegerStatus GetBooleanStatus GetStringStatus";

const FMI3: &str = "GetVersion SetDebugLogging InstantiateModelExchange InstantiateCoSimulation \
InstantiateScheduledExecution FreeInstance EnterInitializationMode ExitInitializationMode EnterEventMode Terminate \
Reset GetFloat32 GetFloat64 GetInt8 GetUInt8 GetInt16 GetUInt16 GetInt32 GetUInt32 GetInt64 GetUInt64 GetBoolean \
GetString GetBinary GetClock SetFloat32 SetFloat64 SetInt8 SetUInt8 SetInt16 SetUInt16 SetInt32 SetUInt32 SetInt64 \
SetUInt64 SetBoolean SetString SetBinary SetClock GetNumberOfVariableDependencies GetVariableDependencies \
GetFMUState SetFMUState FreeFMUState SerializedFMUStateSize SerializeFMUState DeserializeFMUState \
GetDirectionalDerivative GetAdjointDerivative EnterConfigurationMode ExitConfigurationMode GetIntervalDecimal \
GetIntervalFraction GetShiftDecimal GetShiftFraction SetIntervalDecimal SetIntervalFraction SetShiftDecimal \
SetShiftFraction EvaluateDiscreteStates UpdateDiscreteStates EnterContinuousTimeMode CompletedIntegratorStep \
SetTime SetContinuousStates GetContinuousStateDerivatives GetEventIndicators GetContinuousStates \
GetNominalsOfContinuousStates GetNumberOfEventIndicators GetNumberOfContinuousStates EnterStepMode \
GetOutputDerivatives DoStep ActivateModelPartition";

#[test]
fn every_fmi2_and_fmi3_function_is_exported() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let s = Command::new(env!("CARGO"))
        .args(["build", "--release", "-p", "tendon-fmu"])
        .current_dir(&root)
        .status()
        .unwrap();
    assert!(s.success());
    let out = Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(root.join("target/release/libtendon_fmu.so"))
        .output()
        .expect("nm (binutils)");
    let text = String::from_utf8_lossy(&out.stdout);
    let exported: Vec<&str> = text
        .lines()
        .filter_map(|l| l.split_whitespace().nth(2))
        .collect();
    let mut missing = Vec::new();
    for (prefix, names) in [("fmi2", FMI2), ("fmi3", FMI3)] {
        for n in names.split_whitespace() {
            let sym = format!("{prefix}{n}");
            if !exported.contains(&sym.as_str()) {
                missing.push(sym);
            }
        }
    }
    assert!(missing.is_empty(), "not exported: {missing:?}");
    assert_eq!(FMI2.split_whitespace().count(), 44);
    assert_eq!(FMI3.split_whitespace().count(), 75);
}
