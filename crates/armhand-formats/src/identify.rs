//! The scenario that identification writes (`armhand identify --write`, Python's
//! `identify(write=…)`): a heading saying what was applied, then the commented TOML of the
//! base scenario with the identified gains and Δ intervals
//! ([`armhand::analysis::identify::apply_to_scenario`]).

use crate::scenario_toml::commented_toml;
use armhand::analysis::identify::{
    DeltaChoice, FingerFit, HysteresisModel, Identification, TrueDeviation,
};
use armhand::scenario::ScenarioSpec;

/// Whether the finger's lack-of-fit test chose the Prandtl–Ishlinskii model (its
/// `[hand.fingers.hysteresis]` is then written).
pub fn chose_pi(f: &FingerFit) -> bool {
    f.pi.as_ref()
        .is_some_and(|p| p.lack_of_fit.chosen == HysteresisModel::PrandtlIshlinskii)
}

/// The text of the written scenario `spec` (the result of `apply_to_scenario` on the base
/// named `base_label` with `choice` and `truth`): `written_by` names what wrote it (the
/// command line, or the Python call), `delta_quantile` the quantile of `Δ_q`.
pub fn identified_scenario_toml(
    written_by: &str,
    base_label: &str,
    spec: &ScenarioSpec,
    id: &Identification,
    choice: DeltaChoice,
    truth: TrueDeviation,
    delta_quantile: f64,
) -> String {
    let mut text = format!(
        "# Written by `{written_by}` from {base_label}.\n\
         # hand.fingers[i].gains: the identified gains (the k-th smallest finger label of\n\
         # the data is hand.fingers[k]);\n\
         # hand.fingers[i].delta: {};\n\
         # [uncertainty]: hand.fingers[i].delta[b] in [−Δ, Δ], Δ = {}\n\
         # (see identify.json).{}\n",
        match truth {
            TrueDeviation::AtBound => "+Δ, the true gains at the edge of the identified set",
            TrueDeviation::Keep => "as in the base scenario",
            TrueDeviation::Zero => "0, the true plant is the model",
        },
        match choice {
            DeltaChoice::Max => "max_k |a_k − a|".to_string(),
            DeltaChoice::Quantile => format!("the {delta_quantile} quantile of |a_k − a|"),
        },
        if id.fingers.iter().any(chose_pi) {
            "\n# A finger whose lack-of-fit test chose PI has the PI fit's gains and its\n\
             # [hand.fingers.hysteresis] (thresholds, weights ≥ 0, initial 0, width_scale 1)."
        } else {
            ""
        }
    );
    text.push_str(&commented_toml(spec));
    text
}
