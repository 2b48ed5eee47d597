//! The one model interface: a model written here, outside the crate, runs through the same
//! generic run as the rigid and elastic ones (schedule, events that reset the state, outputs,
//! releases, summary); and the run's outputs, as a set, are whole or absent.

mod common;
use common::bin;

use predicates::prelude::*;
use serde_json::{Map, Value};
use space_elevator::climber::{Climber, Leg};
use space_elevator::earth::Earth;
use space_elevator::model::{Event, EventRoots, Model, PanelSpec, PayloadState};
use space_elevator::run::{run, Table};
use space_elevator::scenario::{ReleaseSpec, ReleaseTrigger, RunParams};
use space_elevator::solver::{ModelError, OdeSystem};

/// A libration oscillator α'' = −w²α with one climber (for the schedule) whose release event
/// kicks α' by `kick`: the smallest model, and one whose events change the state.
#[derive(Clone)]
struct Pendulum {
    w: f64,
    kick: f64,
    climbers: Vec<Climber>,
    y0: Vec<f64>,
    kicks: usize,
    /// State-event roots whose count reads 1 at the start and 4,096 afterwards, or none.
    shifting_events: Option<std::cell::Cell<usize>>,
}

impl EventRoots for Pendulum {
    fn event_root_count(&self) -> usize {
        let Some(calls) = &self.shifting_events else {
            return 0;
        };
        calls.set(calls.get() + 1);
        if calls.get() == 1 {
            1
        } else {
            4096
        }
    }
    fn event_root_values(&mut self, _tau: f64, y: &[f64], g: &mut [f64]) -> Result<(), ModelError> {
        g.fill(y[0]);
        Ok(())
    }
}

impl OdeSystem for Pendulum {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        ydot[0] = y[1];
        ydot[1] = -self.w * self.w * y[0];
        Ok(())
    }
}

impl Model for Pendulum {
    fn name(&self) -> &'static str {
        "pendulum"
    }
    fn omega(&self) -> f64 {
        1e-4
    }
    fn earth(&self) -> Earth {
        Earth::default()
    }
    fn climbers(&self) -> &[Climber] {
        &self.climbers
    }
    fn initial_state(&self) -> &[f64] {
        &self.y0
    }
    fn absolute_tolerances(&self, _run: &RunParams) -> Vec<f64> {
        vec![1e-14, 1e-14]
    }
    fn libration(&self, y: &[f64]) -> [f64; 2] {
        [y[0], y[1]]
    }
    fn libration_frequency(&mut self) -> (f64, String) {
        (self.w, "exact".into())
    }
    fn payload_state(&mut self, _k: usize, _tau: f64, _y: &[f64]) -> PayloadState {
        let r = Earth::default().geosynchronous_radius_m();
        PayloadState {
            position_m: [r, 0.0],
            velocity_m_s: [0.0, Earth::default().rotation_rate_rad_s * r],
            speed_along_ribbon_m_s: 0.0,
        }
    }
    fn climber_outputs(
        &mut self,
        tau: f64,
        _y: &[f64],
        out: &mut [[f64; 4]],
    ) -> Result<(), ModelError> {
        for (o, c) in out.iter_mut().zip(&self.climbers) {
            *o = [c.kinematics(tau)[0], 0.0, 0.0, 0.0];
        }
        Ok(())
    }
    fn columns(&self) -> Vec<String> {
        vec!["alpha_rad".into(), "energy_1".into()]
    }
    fn write_row(&mut self, _tau: f64, y: &[f64], row: &mut [f64]) -> Result<(), ModelError> {
        row[0] = y[0];
        row[1] = 0.5 * (y[1] * y[1] + self.w * self.w * y[0] * y[0]);
        Ok(())
    }
    fn on_event(&mut self, event: Event, _tau: f64, y: &mut [f64]) -> Result<bool, ModelError> {
        if let Event::Release { .. } = event {
            y[1] += self.kick;
            self.kicks += 1;
            return Ok(true);
        }
        Ok(false)
    }
    fn summary(&mut self, table: &Table) -> Map<String, Value> {
        let mut m = Map::new();
        m.insert("rows".into(), table.rows.len().into());
        m
    }
    fn plot_panels(&self) -> Vec<PanelSpec> {
        vec![PanelSpec::new(
            "energy",
            "E",
            vec![("E".into(), "energy_1".into(), 1.0)],
        )]
    }
    fn warnings(&self) -> &[String] {
        &[]
    }
    fn event_roots(&mut self) -> Option<&mut dyn EventRoots> {
        if self.shifting_events.is_some() {
            Some(self)
        } else {
            None
        }
    }
}

fn pendulum() -> Pendulum {
    // One leg from τ = 1 to τ ≈ 11 (the arrival ends a segment).
    let leg = Leg {
        start: 1.0,
        from: 0.0,
        to: 0.5,
        cruise_speed: 0.05,
        time_ratio: 0.0,
    };
    Pendulum {
        w: 0.5,
        kick: 0.01,
        climbers: vec![Climber {
            mass_kg: 1.0,
            legs: vec![leg],
        }],
        y0: vec![0.001, 0.0],
        kicks: 0,
        shifting_events: None,
    }
}

#[test]
fn a_model_written_outside_the_crate_runs_with_events_that_reset_its_state() {
    let mut m = pendulum();
    let omega = m.omega();
    let params = RunParams {
        duration_s: Some(20.0 / omega),
        output_interval_s: 0.5 / omega,
        rtol: 1e-11,
        ..RunParams::default()
    };
    let release = ReleaseSpec {
        climber: 0,
        trigger: ReleaseTrigger::Time,
        time_s: Some(5.0 / omega),
        altitude_m: None,
    };
    let r = run(&mut m, &params, &[release], true, &mut |_| {}).unwrap();
    assert_eq!(m.kicks, 1, "the release event fired once");
    // The columns: time, the model's, the climber's.
    assert_eq!(
        &r.table.columns[..4],
        ["t_s", "t_days", "alpha_rad", "energy_1"]
    );
    assert!(r.table.columns.contains(&"climber0_position_m".to_string()));
    assert_eq!(
        r.table.rows.len(),
        41,
        "rows every 0.5 τ over 20 τ, t = 0 included"
    );
    // Energy is conserved except at the kick, where it jumps by the kick's amount.
    let e = r.table.column("energy_1").unwrap();
    let t = r.table.column("t_s").unwrap();
    let (y0, w, k): (f64, f64, f64) = (0.001, 0.5, 0.01);
    let e0 = 0.5 * w * w * y0 * y0;
    let tk: f64 = 5.0;
    let before = y0 * (w * tk).cos();
    let rate = -y0 * w * (w * tk).sin() + k;
    let e1 = 0.5 * (rate * rate + w * w * before * before);
    // The row at the event's instant holds the state the event acted on.
    for (ti, ei) in t.iter().zip(&e) {
        let expected = if ti * omega <= tk * (1.0 + 1e-12) {
            e0
        } else {
            e1
        };
        assert!(
            ((ei - expected) / expected).abs() < 1e-8,
            "τ = {}: {ei:e} vs {expected:e}",
            ti * omega
        );
    }
    // The arrival ends a segment and is recorded; the residual uses the model's frequency:
    // √(α² + (α'/w)²) = √(2E)/w after the kick.
    let s = &r.summary;
    assert_eq!(s.model, "pendulum");
    assert_eq!(s.arrivals.len(), 1);
    let res = s.residual_libration_rad.unwrap();
    assert!(
        ((res - (2.0 * e1).sqrt() / w) / res).abs() < 1e-7,
        "{res:e}"
    );
    assert_eq!(s.releases.len(), 1);
    assert!((s.releases[0].t_s * omega - 5.0).abs() < 1e-9);
    assert_eq!(s.details["rows"], 41);
}

#[test]
fn runs_too_large_for_memory_are_refused_before_integrating() {
    let mut m = pendulum();
    let params = RunParams {
        duration_s: Some(1e12),
        output_interval_s: 1.0,
        ..RunParams::default()
    };
    let e = run(&mut m, &params, &[], false, &mut |_| {}).unwrap_err();
    let text = e.to_string();
    assert!(text.contains("run.output_interval_s"), "{text}");
    assert!(text.contains("1000000 rows"), "{text}");
}

#[test]
fn the_output_set_is_whole_or_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let args = [
        "run",
        "scenarios/thesis-fig4-2.toml",
        "--set",
        "run.duration_s=2e5",
    ];
    bin().args(args).arg("--out").arg(&out).assert().success();
    let before = std::fs::read(out.join("timeseries.csv")).unwrap();
    // A folder where plot.svg goes: the second run, with other numbers, writes nothing.
    std::fs::remove_file(out.join("plot.svg")).unwrap();
    std::fs::create_dir(out.join("plot.svg")).unwrap();
    bin()
        .args(args)
        .args(["--set", "climbers[0].speed_km_h=200", "--out"])
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("plot.svg"))
        .stderr(predicate::str::contains("not a regular file"));
    assert_eq!(std::fs::read(out.join("timeseries.csv")).unwrap(), before);
    let leftovers = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .contains(".tmp")
        })
        .count();
    assert_eq!(leftovers, 0, "no temporary files left behind");
}

#[test]
fn an_output_folder_that_cannot_be_made_is_refused_before_integrating() {
    bin()
        .args([
            "run",
            "scenarios/thesis-fig5-5.toml",
            "--out",
            "/dev/null/out",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("/dev/null/out"))
        .stdout(predicate::str::contains("solver").not());
}

#[test]
fn a_device_or_file_as_the_output_folder_is_refused() {
    bin()
        .args(["run", "scenarios/thesis-fig4-2.toml", "--out", "/dev/null"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "/dev/null exists and is not a folder",
        ));
    use std::os::unix::fs::FileTypeExt;
    assert!(std::fs::metadata("/dev/null")
        .unwrap()
        .file_type()
        .is_char_device());
}

#[test]
fn elastic_residual_uses_the_coupled_pendulum_frequency() {
    // Issue 9 C12: with the uncoupled modal frequency (0.174) Eq. (4.23) gave 0.994 mrad where
    // the amplitude that follows is 1.064 mrad.
    let a = bin()
        .args([
            "run",
            "scenarios/thesis-fig5-5.toml",
            "--json",
            "--set",
            "climbers[0].speed_km_h=230",
            "--set",
            "run.duration_s=4e6",
            "--out",
        ])
        .arg(tempfile::tempdir().unwrap().path())
        .assert()
        .success();
    let v: Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    let res = v["residual_libration_rad"].as_f64().unwrap();
    let amp = v["post_arrival_max_abs_libration_rad"].as_f64().unwrap();
    assert!(((res - amp) / amp).abs() < 0.005, "{res:e} vs {amp:e}");
    let w = v["libration_frequency"].as_f64().unwrap();
    let uncoupled = v["pendulum_frequency"].as_f64().unwrap();
    assert!(w < 0.95 * uncoupled, "coupled {w} vs uncoupled {uncoupled}");
    assert!(v["libration_frequency_source"]
        .as_str()
        .unwrap()
        .contains("gyroscopic"));
}

#[test]
fn a_run_too_large_for_memory_exits_2_naming_the_keys() {
    // The default duration (last arrival + 10 days) at a millisecond output interval.
    bin()
        .args([
            "run",
            "scenarios/thesis-fig4-2.toml",
            "--set",
            "run.output_interval_s=1e-3",
            "--out",
        ])
        .arg(tempfile::tempdir().unwrap().path())
        .assert()
        .code(2)
        .stderr(predicate::str::contains("run.output_interval_s"))
        .stderr(predicate::str::contains("1000000 rows"));
}

#[test]
fn a_model_whose_event_root_count_changes_during_a_run_fails_with_an_error() {
    let mut m = pendulum();
    m.shifting_events = Some(std::cell::Cell::new(0));
    let params = RunParams {
        duration_s: Some(20.0 / m.omega()),
        output_interval_s: 1.0 / m.omega(),
        ..RunParams::default()
    };
    let e = run(&mut m, &params, &[], false, &mut |_| {}).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("event_root_count() is 4096, but it was 1 when the run started"),
        "{text}"
    );
}
