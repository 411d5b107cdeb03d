//! The inputs of `tendon fit` and `tendon design`: any text as a measured-postures CSV (read
//! against the thesis PDM model), as a design spec (its model the human PDM), as a
//! `--param`, and as `--set` changes of the model. Nothing may panic; every refusal is an
//! error value; an accepted change gives a model file that parses again.
#![no_main]
use libfuzzer_sys::fuzz_target;
use tendon_fit::design::Spec;
use tendon_fit::{Data, Param};

const PDM: &str = include_str!("../../models/thesis/pdm_anatomical.toml");
const HUMAN: &str = include_str!("../../models/human/ecrl_fdp_pdm.toml");

fuzz_target!(|data: &[u8]| {
    let Some((&selector, rest)) = data.split_first() else {
        return;
    };
    let text = String::from_utf8_lossy(rest);
    static MODEL: std::sync::OnceLock<tendon_model::Model> = std::sync::OnceLock::new();
    let model = MODEL.get_or_init(|| {
        tendon_model::Model::parse(PDM, "pdm.toml", 32, 64).expect("the shipped model parses")
    });
    match selector % 4 {
        0 => {
            let _ = Data::parse(&text, "data.csv", model);
        }
        1 => {
            let _ = Spec::parse::<32, 64>(&text, "spec.toml", |_| {
                Ok((HUMAN.to_string(), "human.toml".to_string()))
            });
        }
        2 => {
            if let Ok(p) = Param::parse(&text) {
                assert!(p.lo < p.hi && p.lo.is_finite() && p.hi.is_finite());
            }
        }
        _ => {
            // `NAME=VALUE` pairs, one per line, as `tendon solve --set` takes them.
            let changes: Vec<(&str, f64)> = text
                .lines()
                .filter_map(|l| l.split_once('='))
                .filter_map(|(n, v)| Some((n.trim(), v.trim().parse().ok()?)))
                .take(8)
                .collect();
            if let Ok((_, edited)) =
                tendon_model::edit::with_values(PDM, "pdm.toml", &changes, 32, 64)
            {
                assert!(
                    tendon_model::Model::parse(&edited, "edited.toml", 32, 64).is_ok(),
                    "an accepted change must give a model file that parses again"
                );
            }
        }
    }
});
