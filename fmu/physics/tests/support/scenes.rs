//! Scenes shared by the step bench and the tests (through `#[path]`).

use ves_physics::scenario::{CentrelineSpec, RadiusSpec};
use ves_physics::{DriveMode, Scenario, Schedule};

/// The bench's curved colon: a `segments`-segment, 1 m scope held 0.8 m deep in a tight
/// (7 mm lumen radius), three-dimensional spline colon (15 / 33 / 58 active contacts at
/// 20 / 60 / 120 segments after 300 steps).
pub fn curved(segments: usize) -> Scenario {
    let mut sc = Scenario::default_fig12();
    sc.internal_step = 0.002;
    sc.scope.length = 1.0;
    sc.scope.segments = segments;
    sc.scope.grading = 1.0;
    sc.colon.centreline = CentrelineSpec::Spline {
        points: vec![
            [0.0, 0.0, 0.0],
            [0.15, 0.0, 0.0],
            [0.3, 0.08, 0.0],
            [0.35, 0.22, 0.03],
            [0.25, 0.35, 0.05],
            [0.1, 0.4, 0.03],
            [0.0, 0.5, 0.0],
            [0.05, 0.65, -0.02],
            [0.2, 0.7, 0.0],
        ],
    };
    sc.colon.radius = RadiusSpec::Constant { value: 0.007 };
    sc.drive.mode = DriveMode::Motion;
    sc.drive.initial_depth = 0.8;
    sc.drive.insertion = Schedule::Constant { value: 0.8 };
    sc
}
