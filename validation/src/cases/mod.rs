//! The case catalogue.

pub mod adult;
pub mod analytic_cases;
pub mod convergence;
pub mod crosscheck;
pub mod fig12;
pub mod fig12_picture;
pub mod fig8;
pub mod seed2;
pub mod seed2_deformable;

use crate::case::CaseSpec;

/// All cases, in report order.
#[must_use]
pub fn catalogue() -> Vec<CaseSpec> {
    vec![CaseSpec {
        name: "adult",
        title: "Adult colonoscopy (the main job): scripted expert and novice against real handle forces",
        reference: "Appleyard et al. 2000 (handle forces in real colonoscopy: peak push 43 N, pushes above \
            9.8 N only ~5 % of the time): the scripted expert must reach the cecum inside that envelope, the \
            novice's steady push must leave it (miss the cecum, exceed 43 N, or push above 9.8 N at least \
            twice as long). Colon and scope values and their sources are in the scenario file.",
        scenario: Some("fmu/physics/scenarios/adult_colonoscopy.toml and adult_novice.toml (embedded cases adult, adult_novice)"),
        fast: false,
        cost: 60,
        run: adult::run,
    },
    CaseSpec {
        name: "fig12",
        title: "VES Fig. 12: constant-thrust insertion, position and reactive force",
        reference: "Ikuta, Takeichi and Namiki 1998, \"Virtual Endoscope System with Force Sensation\" \
            (the VES paper), §5.6 and Fig. 12(b)(c): described behaviour — the tip slows between ~30 and \
            40 s where it meets the bend of the \
            cubic-parabola centreline, the reactive force peaks there and decreases after the tip has turned \
            along the centreline (~40 s). No digitized curve: the paper gives no numeric parameters.",
        scenario: Some("fmu/physics/scenarios/fig12.toml (embedded default)"),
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
        scenario: Some("fmu/physics/scenarios/fig12.toml (embedded default)"),
        fast: true,
        cost: 29,
        run: fig12_picture::run,
    },
    CaseSpec {
        name: "fig8",
        title: "VES Fig. 8: free mode and elastic mode of the VES-II servo (simulated rig)",
        reference: "Ikuta et al., VES paper §4.2 and Fig. 8(a)(b): free mode — reactive force almost zero; elastic \
            mode — force rises linearly with deformation for three virtual spring stiffnesses, diverges from the \
            theoretical line when the rollers slip, and the endoscope returns to where contact began. Curves from \
            the device bridge's closed loop (`ves_device_bridge::fig8`).",
        scenario: Some("device-bridge RigConfig::default() (device-bridge/rig.toml); slip: rollers.preload_n = 4.5"),
        fast: true,
        cost: 10,
        run: fig8::run,
    },
    CaseSpec {
        name: "seed2",
        title: "Beam-element report setup: 10-element scope in a rigid 1.38 m planar colon at constant \
            rear velocity",
        reference: "Gupta and Agarwal 2019, \"Flexible Endoscopic Robot\" (B. Tech. project report, IIT \
            Delhi; a beam-element model of an endoscope in a deformable colon), tables 2–3 and \"Simulation \
            Details\" (10-element 0.6 m scope, EI 0.003, EA 700; 23-element 1.38 m colon, 30 mm inner diameter, μ = 0.4; constant rear velocity; \
            5 s in 20,000 steps). The report gives no force curve, so the checks are plausibility bands \
            (hand forces in colonoscopy, Appleyard et al. 2000) and the tip following the lumen.",
        scenario: Some("validation/cases/seed2.toml"),
        fast: false,
        cost: 40,
        run: seed2::run,
    },
    CaseSpec {
        name: "seed2_deformable",
        title: "Beam-element report setup in a deformable, anchored 1.38 m planar colon (the report's own \
            setup)",
        reference: "Gupta and Agarwal 2019, \"Flexible Endoscopic Robot\", tables 2–3 and \"Simulation \
            Details\": the 23-element colon (EA 500, EI 0.0025, 0.08532 kg/m) anchored at three positions, \
            the 10-element scope pushed at constant rear velocity, μ = 0.4, 5 s in 20,000 steps, planar. The \
            report gives no force curve: plausibility bands (Appleyard et al. 2000), the colon moving, the \
            anchors holding, the motion staying planar; forces, colon deformation and scope stress over time, \
            and both bodies at four instants.",
        scenario: Some("validation/cases/seed2_deformable.toml"),
        fast: false,
        cost: 40,
        run: seed2_deformable::run,
    },
    CaseSpec {
        name: "analytic",
        title: "Analytic cases: cantilever, capstan, stick/slip, Euler buckling, straight lumen",
        reference: "Closed forms of beam theory and the capstan equation: cantilever δ = FL³/(3EI), \
            θ = FL²/(2EI); capstan T_pull/T_hold = e^(μΘ); Coulomb stick below μ_s N, sliding force μ_d N; Euler buckling of a clamped-free \
            segment P_cr = π²EI/(4L²); straight lumen: tip advance = shaft advance, handle force = μ × normal load. \
            Setups in validation/src/analytic.rs.",
        scenario: Some("built in code: ves_validation::analytic::base_scenario"),
        fast: false,
        cost: 35,
        run: analytic_cases::run,
    },
    CaseSpec {
        name: "convergence",
        title: "Convergence: handle force and tip path vs segment count and internal step",
        reference: "Self-convergence between successive refinements (segments 10/20/40/80 at 1 ms; step \
            2/1/0.5/0.25 ms at 20 segments); the report states where changes drop below 2 %.",
        scenario: Some("validation/cases/convergence.toml"),
        fast: false,
        cost: 50,
        run: convergence::run,
    },
    CaseSpec {
        name: "solver_crosscheck",
        title: "Solver cross-check: Clarabel vs cvxpy + ECOS on sampled conic programs",
        reference: "Independent interior-point solver (ECOS through cvxpy, Python venv of scripts/setup-venv.sh) \
            on the programs exported by Simulation::last_problem(); objective, primal and impulses within 1e-5 relative.",
        scenario: Some("fmu/physics/scenarios/fig12.toml and validation/cases/convergence.toml (N = 20)"),
        fast: false,
        cost: 20,
        run: crosscheck::run,
    }]
}
