//! Flies the notional laydown case from its JSON and prints the summary and events.
use chutesim_core::config::ScenarioConfig;
use chutesim_core::dynamics::nine::NineDof;
use chutesim_core::integrator::Method;
use chutesim_core::mission::{simulate, OutputMode, SimOptions};
use chutesim_core::model::Model;

fn main() {
    let path = std::env::args()
        .nth(1)
        .unwrap_or("rust/core/tests/data/notional_laydown.json".into());
    let cfg = ScenarioConfig::from_json(&std::fs::read_to_string(path).unwrap()).unwrap();
    let model = Model::compile(&cfg).unwrap();
    let dyn9 = NineDof::new(model);
    let opts = SimOptions::new(
        Method::Dopri5 {
            rtol: 1e-6,
            atol: 1e-6,
            h_max: 0.05,
            h_init: 0.0,
        },
        OutputMode::Interval(0.5),
    );
    let t0 = std::time::Instant::now();
    let r = simulate(&dyn9, &opts).unwrap();
    let dt = t0.elapsed();
    println!("status {:?} {} in {:?}", r.status, r.message, dt);
    println!("{:#?}", r.summary);
    for e in &r.events {
        println!(
            "{:>16} {:>24} t={:.4} alt={:.2} x={:.1} q={:.0} T={:.0} ax_g={:.2}",
            e.name,
            e.kind,
            e.t_s,
            -e.obs.position_m[2],
            e.obs.position_m[0],
            e.obs.q_pa,
            e.obs.riser_force_n,
            e.obs.axial_accel_mps2 / 9.80665
        );
    }
    if let Some(rec) = &r.recording {
        for (t, o) in rec.t_s.iter().zip(&rec.obs) {
            println!("t={:6.2} alt={:7.1} x={:7.1} V={:6.1} theta={:6.1} alpha={:6.1} sw={:5.1} eta={:6.1} T={:8.0} CdS={:5.2} ax={:6.2}g", t, -o.position_m[2], o.position_m[0], o.airspeed_mps, o.euler_rad[0].to_degrees(), o.alpha_rad.to_degrees(), o.swing_rad.to_degrees(), o.eta_rad.to_degrees(), o.riser_force_n, o.drag_area_m2, o.axial_accel_mps2/9.80665);
        }
    }
}
