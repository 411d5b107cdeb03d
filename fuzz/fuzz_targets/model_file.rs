//! Model files: any text through the parser and validator, then (if accepted) the network
//! and joint build. Nothing may panic; every refusal is an error value. (Solving arbitrary
//! networks is the `solver` target's job; here a short solve runs for small inputs only,
//! to keep the parser's execution rate high.)
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "balance.rs"]
mod balance;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let Ok(model) = tendon_model::Model::parse(&text, "fuzz.toml", 32, 64) else {
        return;
    };
    let net = match model.build::<f64, 32, 64>() {
        Ok((n, _joints)) => n,
        Err(_) => return, // e.g. Thelen parameters the core refuses: an error, not a panic
    };
    if data.len() > 600 {
        return;
    }
    let settings = tendon_core::equilibrium::Settings {
        max_iterations: 10,
        ..model.solver.settings()
    };
    if let Ok(s) = tendon_core::equilibrium::solve(&net, None, &settings) {
        if s.converged {
            assert!(
                s.force.iter().all(|f| f.is_finite()),
                "converged with a non-finite force"
            );
            assert!(s.residual.is_finite());
            balance::assert_balanced(&net, &s, &settings);
        }
    }
});
