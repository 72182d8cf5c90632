//! The case catalogue.

pub mod fig12;
pub mod fig12_picture;

use crate::case::CaseSpec;

/// All cases, in report order.
#[must_use]
pub fn catalogue() -> Vec<CaseSpec> {
    vec![CaseSpec {
        name: "fig12",
        title: "VES Fig. 12: constant-thrust insertion, position and reactive force",
        reference: "Ikuta et al., VES paper §5.6 and Fig. 12(b)(c) (shared/seeds/000_e1fb070c57163418.txt): \
            described behaviour — the tip slows between ~30 and 40 s where it meets the bend of the \
            cubic-parabola centreline, the reactive force peaks there and decreases after the tip has turned \
            along the centreline (~40 s). No digitized curve: the paper gives no numeric parameters.",
        scenario: Some("fmu/physics/scenarios/default.toml (embedded default)"),
        fast: true,
        cost: 30,
        run: fig12::run,
    },
    CaseSpec {
        name: "fig12_picture",
        title: "VES Fig. 12(a): scope, colon circles and reactive-force vectors",
        reference: "Ikuta et al., VES paper Fig. 12(a): \"The thick line represents the endoscope and the \
            successive circles depict shape of the colon. The straight thin lines spreading from each joint \
            are the reactive force vectors.\" Rendered from the same run as `fig12`.",
        scenario: Some("fmu/physics/scenarios/default.toml (embedded default)"),
        fast: true,
        cost: 29,
        run: fig12_picture::run,
    }]
}
