use gaitlab::app;
use gaitlab::models::slip::Slip;
use gaitlab_runtime::gait::*;
use gaitlab_runtime::hybrid::SimOptions;
use gaitlab_runtime::walker::Walker;
fn main() {
    let w = Walker::with_defaults(Slip).unwrap();
    let g = app::find_gait(&w, &app::WalkOptions::default()).unwrap();
    let opts = SimOptions::default();
    let fd = period_map_jacobian_fd(&w, &g.fixed_point.point, 1, &opts, 1e-6).unwrap();
    println!("var {}", g.fixed_point.monodromy);
    println!("fd {}", fd);
}
