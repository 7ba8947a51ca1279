//! Telemetry: the entity paths and their row counts, in memory
//! and in a saved `.rrd`; transition lines; a recording cut by Ctrl-C; a
//! viewer that goes away; `serpens plot`.

use std::collections::BTreeMap;
use std::os::unix::process::CommandExt as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use serpens::scene::Scene;
use serpens::sim::{Simulation, SimulationOptions};
use serpens::telemetry::rerun::StoreKind;
use serpens::telemetry::rerun::external::arrow::array::{
    Array as _, FixedSizeListArray, Float32Array, StringArray,
};
use serpens::telemetry::rerun::log::{Chunk, LogMsg};
use serpens::telemetry::rerun::sink::MemorySinkStorage;
use serpens::telemetry::{Recording, RecordingOptions, TIMELINE, Telemetry, TelemetryPlugin};

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)
}

fn serpens() -> Command {
    Command::new(env!("CARGO_BIN_EXE_serpens"))
}

/// Per entity path and archetype field: temporal rows, and whether static
/// data was logged there. Only the recording store (not the blueprint).
#[derive(Debug, Default, PartialEq)]
struct Contents {
    rows: BTreeMap<(String, String), usize>,
    statics: BTreeMap<(String, String), usize>,
    /// Per entity path and field of static data: how many instances (e.g. graph nodes).
    static_instances: BTreeMap<(String, String), usize>,
    /// Per entity path and field of temporal data: how many instances in all.
    instances: BTreeMap<(String, String), usize>,
    /// The static graph node ids and edges (`from → to`) per entity path.
    node_ids: BTreeMap<String, Vec<String>>,
    /// `sim_time` of every row of the transition log.
    transition_times: Vec<f64>,
    /// The blueprint's view queries (`+ /cpg/out/yaw`, `+ /robot/**`).
    view_queries: Vec<String>,
}

fn contents(messages: impl IntoIterator<Item = LogMsg>) -> Contents {
    let mut c = Contents::default();
    for msg in messages {
        let LogMsg::ArrowMsg(store, arrow) = msg else { continue };
        let chunk = Chunk::from_arrow_msg(&arrow).expect("a chunk decodes");
        if store.kind() != StoreKind::Recording {
            for descriptor in chunk.component_descriptors().filter(|d| d.component.ends_with(":query")) {
                if let Some(list) = chunk.components().get_array(descriptor.component) {
                    let queries = list.values().as_any().downcast_ref::<StringArray>().expect("utf8 queries");
                    c.view_queries.extend(queries.iter().flatten().map(String::from));
                }
            }
            continue;
        }
        let path = chunk.entity_path().to_string();
        if path.starts_with("/__") {
            continue; // recording properties
        }
        for descriptor in chunk.component_descriptors() {
            let key = (path.clone(), descriptor.component.to_string());
            let into = if chunk.is_static() { &mut c.statics } else { &mut c.rows };
            *into.entry(key.clone()).or_default() += chunk.num_rows();
            if !chunk.is_static()
                && let Some(list) = chunk.components().get_array(descriptor.component)
            {
                *c.instances.entry(key.clone()).or_default() += list.values().len();
            }
            if chunk.is_static()
                && let Some(list) = chunk.components().get_array(descriptor.component)
            {
                *c.static_instances.entry(key.clone()).or_default() += list.values().len();
                if key.1 == "GraphNodes:node_ids" {
                    let ids = list.values().as_any().downcast_ref::<StringArray>().expect("utf8 ids");
                    c.node_ids
                        .entry(path.clone())
                        .or_default()
                        .extend(ids.iter().flatten().map(String::from));
                }
            }
        }
        if path == "/cpg/transitions" {
            let times = chunk.timelines().get(&TIMELINE.into()).expect("on sim_time");
            c.transition_times.extend(times.times_raw().iter().map(|&ns| ns as f64 * 1e-9));
        }
    }
    c.transition_times.sort_by(f64::total_cmp);
    c
}

/// A simulation of `scene` (with physics or not) recording to memory
/// through the plugin `configure` makes; the storage holds what it sends.
fn recorded_to_memory(
    scene: &Scene,
    physics: bool,
    configure: impl FnOnce(TelemetryPlugin) -> TelemetryPlugin,
) -> (Simulation, MemorySinkStorage) {
    let mut sim = Simulation::with_options(scene, SimulationOptions::default().physics(physics)).unwrap();
    let (recording, storage) = Recording::memory(&scene.name).unwrap();
    sim.record_to(configure(TelemetryPlugin::new(recording)));
    (sim, storage)
}

/// `duration` s of the preset `name` recorded to memory at `sample_hz`, sent
/// every 5 simulated seconds (not by wall time: the batches are the same on any machine).
fn memory_run(name: &str, duration: f64, sample_hz: f64) -> Contents {
    memory_run_with(name, duration, |plugin| {
        plugin.sample_hz(sample_hz).with_flush_seconds(5.0).with_flush_interval(Duration::MAX)
    })
}

fn memory_run_with(
    name: &str,
    duration: f64,
    configure: impl FnOnce(TelemetryPlugin) -> TelemetryPlugin,
) -> Contents {
    let scene = Scene::load(scene(name)).unwrap();
    let (mut sim, storage) = recorded_to_memory(&scene, scene.simulation().physics, configure);
    let steps = (duration / scene.simulation().dt).round() as u64;
    for _ in 0..steps {
        sim.step().unwrap();
    }
    sim.finish_recording().unwrap();
    contents(storage.take())
}

/// What an `.rrd` file holds, decoded to its end.
fn decode(path: &Path) -> Contents {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let messages: Vec<LogMsg> = re_log_encoding::DecoderApp::decode_eager(file)
        .unwrap()
        .collect::<Result<_, _>>()
        .expect("the file decodes to the end");
    contents(messages)
}

fn rows(c: &Contents, path: &str, field: &str) -> usize {
    c.rows.get(&(path.to_string(), field.to_string())).copied().unwrap_or(0)
}

/// Values in all at `path` (a row of one per series per sample).
fn values(c: &Contents, path: &str) -> usize {
    c.instances.get(&(path.to_string(), "Scalars:scalars".to_string())).copied().unwrap_or(0)
}

#[test]
fn a_short_run_holds_every_entity_path_with_one_row_per_sample() {
    // 6 s at 50 Hz: t = 0, 0.02, …, 6 → 301 samples, sent in two batches
    // (every 5 simulated seconds, and the rest at the end).
    let c = memory_run("sidewinding.ron", 6.0, 50.0);
    let n = 301;
    // One entity per layer and unit, a value per joint (per unit for the RGL) at every sample.
    for path in ["/cpg/rgl/theta", "/cpg/rgl/output"] {
        assert_eq!((rows(&c, path, "Scalars:scalars"), values(&c, path)), (n, 2 * n), "{path}");
        assert_eq!(c.static_instances.get(&(path.into(), "SeriesLines:names".into())), Some(&2), "{path}");
    }
    for unit in ["pitch", "yaw"] {
        for path in [
            format!("/cpg/pgl/{unit}/output"),
            format!("/cpg/mnl/{unit}/y"),
            format!("/cpg/out/{unit}"),
            format!("/robot/joints/{unit}/angle"),
            format!("/robot/joints/{unit}/torque"),
        ] {
            assert_eq!((rows(&c, &path, "Scalars:scalars"), values(&c, &path)), (n, 6 * n), "{path}");
            let statics = |field: &str| c.static_instances.get(&(path.clone(), field.to_string())).copied();
            assert_eq!(
                (statics("SeriesLines:names"), statics("SeriesLines:colors")),
                (Some(6), Some(6)),
                "{path}"
            );
        }
    }
    assert!(!c.rows.keys().any(|(p, _)| p.starts_with("/cpg/out/yaw/")), "no entity per joint");
    for i in 0..13 {
        let path = format!("/robot/links/{i}");
        assert_eq!(rows(&c, &path, "Transform3D:translation"), n, "{path}");
        assert_eq!(rows(&c, &path, "Transform3D:quaternion"), n, "{path}");
        assert_eq!(c.statics.get(&(path.clone(), "Boxes3D:half_sizes".into())), Some(&1), "{path}");
    }
    assert!(!c.rows.contains_key(&("/robot/links/13".into(), "Transform3D:translation".into())));
    assert_eq!(rows(&c, "/robot/com", "Points3D:positions"), n);
    assert_eq!(rows(&c, "/robot/com", "LineStrips3D:strips"), 2, "the trail once per batch");
    for metric in ["speed", "heading", "energy"] {
        assert_eq!(rows(&c, &format!("/metrics/{metric}"), "Scalars:scalars"), n, "{metric}");
    }
    // The ground grows with the robot's path: logged at the start, and again if the robot nears its edge.
    assert!(rows(&c, "/ground", "Boxes3D:half_sizes") >= 1);
    assert!(rows(&c, "/ground/grid", "LineStrips3D:strips") >= 1);
    // The graph: colours live (about 10 Hz: every 5th sample at 50 Hz).
    assert_eq!(rows(&c, "/cpg/graph", "GraphNodes:colors"), n.div_ceil(5));
    assert!(c.transition_times.is_empty(), "sidewinding has no transitions");
}

#[test]
fn columns_go_out_by_wall_time_and_at_the_latest_by_simulated_time() {
    // 1 s at 10 Hz: 11 samples. The COM trail is logged once per batch.
    let batches = |c: &Contents| rows(c, "/robot/com", "LineStrips3D:strips");
    let by_wall_time =
        memory_run_with("sidewinding.ron", 1.0, |p| p.sample_hz(10.0).with_flush_interval(Duration::ZERO));
    assert_eq!(batches(&by_wall_time), 11, "an interval of zero sends at every sample");
    let by_sim_time = memory_run_with("sidewinding.ron", 1.0, |p| {
        p.sample_hz(10.0).with_flush_seconds(0.3).with_flush_interval(Duration::MAX)
    });
    assert_eq!(batches(&by_sim_time), 4, "every 3 samples, and the last 2 at the end");
    for c in [&by_wall_time, &by_sim_time] {
        assert_eq!(rows(c, "/cpg/mnl/yaw/y", "Scalars:scalars"), 11, "every sample, once");
    }
}

#[test]
fn an_idle_sender_takes_a_batch_every_five_simulated_seconds() {
    // 12 s at 10 Hz: 121 samples. The wall-time interval never comes; the
    // sender, idle long before the next 5 s are buffered, takes them at
    // t ≈ 4.9 s and ≈ 9.9 s, and the rest goes at the end.
    let batches = |c: &Contents| rows(c, "/robot/com", "LineStrips3D:strips");
    let idle = memory_run_with("sidewinding.ron", 12.0, |p| {
        p.sample_hz(10.0).with_flush_interval(Duration::from_secs(3600))
    });
    assert!((2..=3).contains(&batches(&idle)), "{} batches", batches(&idle));
    assert_eq!(rows(&idle, "/cpg/mnl/yaw/y", "Scalars:scalars"), 121, "every sample, once");
    assert_eq!(rows(&idle, "/robot/links/12", "Transform3D:translation"), 121);
    // By simulated time only: no idle sends.
    let simulated = memory_run_with("sidewinding.ron", 12.0, |p| {
        p.sample_hz(10.0).with_flush_seconds(1000.0).with_flush_interval(Duration::MAX)
    });
    assert_eq!(batches(&simulated), 1);
}

#[test]
fn networks_spawned_and_despawned_mid_run_are_recorded_while_they_run() {
    use serpens::cpg::{CpgPlugin, despawn_network, spawn_network};
    use serpens::telemetry::finish_telemetry;
    let (mut world, mut schedule) = (bevy_ecs::world::World::new(), bevy_ecs::schedule::Schedule::default());
    CpgPlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
    let (recording, storage) = Recording::memory("figure 8s").unwrap();
    TelemetryPlugin::new(recording)
        .sample_hz(10.0)
        .with_flush_interval(Duration::MAX)
        .add_to(&mut world, &mut schedule);
    let mut run_one_second = |world: &mut bevy_ecs::world::World| {
        for _ in 0..240 {
            schedule.run(world);
            world.clear_trackers();
        }
    };
    let mut spec = serpens::model::network::figure8();
    let first = spawn_network(&mut world, &spec).unwrap();
    run_one_second(&mut world);
    spec.name = "second".into();
    spawn_network(&mut world, &spec).unwrap();
    run_one_second(&mut world);
    assert!(despawn_network(&mut world, first));
    run_one_second(&mut world);
    finish_telemetry(&mut world).unwrap();
    let c = contents(storage.take());
    // The first network (alone when found: no prefix) from t = 0 until it goes
    // (its unsent columns go out then, not lost); the second (found beside it:
    // under its name) from the sample after it came.
    let first_rows = rows(&c, "/cpg/mnl/unit1/y", "Scalars:scalars");
    let second_rows = rows(&c, "/second/cpg/mnl/unit1/y", "Scalars:scalars");
    assert!((20..=22).contains(&first_rows), "first: {first_rows} samples");
    assert!((19..=21).contains(&second_rows), "second: {second_rows} samples");
}

#[test]
fn a_flush_mid_run_puts_every_sample_so_far_in_the_stream() {
    // Chunks are built and sent on a thread of their own; `flush` waits for it.
    let scene = Scene::load(scene("sidewinding.ron")).unwrap();
    let (mut sim, storage) = recorded_to_memory(&scene, true, |p| {
        p.sample_hz(50.0).with_flush_seconds(1000.0).with_flush_interval(Duration::MAX)
    });
    sim.run(1.0).unwrap();
    let mut telemetry = sim.world_mut().resource_mut::<Telemetry>();
    telemetry.flush();
    telemetry.recording_mut().stream().flush_blocking().unwrap();
    let so_far = contents(storage.take());
    assert_eq!(rows(&so_far, "/cpg/mnl/yaw/y", "Scalars:scalars"), 51, "t = 0, 0.02, …, 1");
    assert_eq!(rows(&so_far, "/robot/links/12", "Transform3D:translation"), 51);
    assert!(telemetry.error().is_none());
    sim.run(1.0).unwrap();
    sim.finish_recording().unwrap();
    let rest = contents(storage.take());
    assert_eq!(rows(&rest, "/cpg/mnl/yaw/y", "Scalars:scalars"), 50, "the second second, once");
}

#[test]
fn feedback_signals_are_recorded_next_to_the_cpg() {
    // 8 s at 10 Hz: 81 samples of the sensors and of the controller.
    let c = memory_run("sidewinding_heading_hold.ron", 8.0, 10.0);
    for path in [
        "/feedback/sensors/mean_heading",
        "/feedback/sensors/course",
        "/feedback/heading/error",
        "/feedback/heading/correction",
        "/cpg/out/yaw",
    ] {
        assert_eq!(rows(&c, path, "Scalars:scalars"), 81, "{path}");
    }
    // Phase feedback: one input series per modulated joint.
    let c = memory_run("lateral_undulation_torque_feedback.ron", 8.0, 10.0);
    for k in 0..6 {
        let path = format!("/feedback/torque/yaw/{k}/input");
        assert_eq!(rows(&c, &path, "Scalars:scalars"), 81, "{path}");
    }
    assert!(!c.rows.keys().any(|(p, _)| p.starts_with("/feedback/torque/pitch")), "only the yaw unit");
}

#[test]
fn without_physics_only_the_cpg_is_recorded() {
    let c = memory_run("figure8.ron", 1.0, 10.0);
    assert_eq!(rows(&c, "/cpg/rgl/theta", "Scalars:scalars"), 11);
    assert_eq!(rows(&c, "/cpg/out/unit2", "Scalars:scalars"), 11);
    assert!(c.rows.keys().all(|(p, _)| p.starts_with("/cpg/")), "{:?}", c.rows.keys());
}

#[test]
fn transitions_log_a_line_when_they_start_and_when_they_end() {
    let scene = Scene::load(scene("rolling_to_sidewinding.ron")).unwrap();
    let t = &scene.file.transitions;
    let (start, end) = (t[0].start, t[0].start + t[0].duration);
    let c = memory_run("rolling_to_sidewinding.ron", end + 0.5, 10.0);
    assert!(!c.transition_times.is_empty());
    let dt = scene.simulation().dt;
    assert!((c.transition_times[0] - start).abs() <= dt + 1e-9, "first line at {}", c.transition_times[0]);
    let last = *c.transition_times.last().unwrap();
    assert!((last - end).abs() <= dt + 1e-9, "last line at {last}, the transition ends at {end}");
}

#[test]
fn a_change_issued_mid_run_logs_its_start_and_end() {
    // Steps without a sample or a transition are skipped by telemetry; a
    // change issued between two samples (t = 1.05 s, samples every 0.1 s)
    // starts at once: its first line is at its start, not at the next sample.
    use serpens::cpg::{ChangeParameter, Start};
    use serpens::model::network::{NamedParameter, UnitParameter};
    use serpens::model::transition::TransitionShape;
    let scene = Scene::load(scene("sidewinding.ron")).unwrap();
    let (mut sim, storage) = recorded_to_memory(&scene, false, |p| p.sample_hz(10.0));
    sim.run(1.05).unwrap();
    let (root, now) = (sim.network(0), sim.time());
    let frequency = NamedParameter::Unit("yaw".into(), UnitParameter::Frequency);
    ChangeParameter::new(frequency, 0.6, 1.0)
        .shape(TransitionShape::Smootherstep)
        .start(Start::Now)
        .apply_to(sim.world_mut(), root)
        .unwrap();
    sim.run(2.0).unwrap();
    sim.finish_recording().unwrap();
    let c = contents(storage.take());
    let dt = scene.simulation().dt;
    let near = |t: f64| c.transition_times.iter().any(|&at| (at - t).abs() <= dt + 1e-9);
    assert!(near(now) && near(now + 1.0), "lines at {:?}, the change from {now} s", c.transition_times);
}

#[test]
fn a_saved_rrd_decodes_to_what_memory_holds() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("sw.rrd");
    let out = serpens()
        .arg("run")
        .arg(scene("sidewinding.ron"))
        .args(["--duration", "1.5", "--sample-hz", "50", "--rrd"])
        .arg(&rrd)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains(&format!("recording: {}", rrd.display())), "{stdout}");
    let from_file = decode(&rrd);
    let from_memory = memory_run("sidewinding.ron", 1.5, 50.0);
    assert_eq!(from_file.rows, from_memory.rows);
    assert_eq!(from_file.statics.keys().collect::<Vec<_>>(), from_memory.statics.keys().collect::<Vec<_>>());
    let leftovers: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(leftovers, ["sw.rrd"], "no temporary file is left");
}

/// `serpens run --no-footer`: no footer, so the writer keeps no per-chunk
/// index in memory. The file still decodes to everything and verifies
/// (footers aside).
#[test]
fn a_recording_without_its_footer_decodes_and_verifies() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("long.rrd");
    let scene = Scene::load(scene("sidewinding.ron")).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    let options = RecordingOptions {
        name: scene.name.clone(),
        file: Some(rrd.clone()),
        no_footer: true,
        ..Default::default()
    };
    sim.record_to(TelemetryPlugin::new(Recording::open(&options).unwrap()).sample_hz(50.0));
    for _ in 0..(1.5 / scene.simulation().dt).round() as u64 {
        sim.step().unwrap();
    }
    sim.finish_recording().unwrap();
    assert_eq!(decode(&rrd).rows, memory_run("sidewinding.ron", 1.5, 50.0).rows);
    if let Some(ok) = rerun_verify(&rrd, &["--check-footers", "false"]) {
        assert!(ok, "rerun rrd verify --check-footers false accepts a recording without its footer");
    }
}

/// `rerun rrd verify FILE`, when the viewer's CLI is installed.
fn rerun_verify(path: &Path, flags: &[&str]) -> Option<bool> {
    let out = Command::new("rerun").args(["rrd", "verify"]).args(flags).arg(path).output().ok()?;
    if !out.status.success() {
        eprintln!("{}", String::from_utf8_lossy(&out.stderr));
    }
    Some(out.status.success())
}

/// Start a long recorded run, interrupt it after `delay`, and check what it left.
fn interrupt_after(delay: std::time::Duration) {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("cut.rrd");
    let csv = dir.path().join("cut.csv");
    let child = serpens()
        .arg("run")
        .arg(scene("sidewinding.ron"))
        .args(["--duration", "100000", "--quiet", "--rrd"])
        .arg(&rrd)
        .arg("--csv")
        .arg(&csv)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(delay);
    let status = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    if out.status.code().is_none() {
        // Interrupted before the process could install its handler: it wrote nothing.
        assert!(left.is_empty(), "after {delay:?}: {left:?}");
        return;
    }
    assert_eq!(out.status.code(), Some(130), "after {delay:?}: {err}");
    assert!(err.contains("cut.rrd is a complete recording up to then"), "{err}");
    assert_eq!(left.len(), 2, "the CSV and the recording, no temporary files: {left:?}");
    let c = decode(&rrd);
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.ends_with('\n'), "the CSV ends on a whole row");
    let csv_rows = text.lines().count() - 1;
    // Every CSV row is a sample of the recording too (both at 100 Hz).
    assert_eq!(rows(&c, "/cpg/rgl/theta", "Scalars:scalars"), csv_rows, "after {delay:?}");
    assert!(csv_rows >= 1, "the t = 0 row at least");
    if let Some(ok) = rerun_verify(&rrd, &[]) {
        assert!(ok, "rerun rrd verify accepts the file cut after {delay:?}");
    }
}

#[test]
fn ctrl_c_at_any_moment_leaves_a_complete_recording_and_csv() {
    // While starting up, within the first batch, and after several batches.
    for ms in [40, 300, 2500] {
        interrupt_after(std::time::Duration::from_millis(ms));
    }
}

#[test]
fn by_default_a_run_writes_runs_scene_rrd_and_says_how_to_open_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = serpens()
        .current_dir(dir.path())
        .arg("run")
        .arg(scene("figure8.ron"))
        .args(["--duration", "0.5"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("recording: runs/figure8.rrd (open it with `rerun runs/figure8.rrd`)"),
        "{stdout}"
    );
    assert!(dir.path().join("runs/figure8.rrd").metadata().unwrap().len() > 0);
    // --no-rrd: nothing written.
    let other = tempfile::tempdir().unwrap();
    let out = serpens()
        .current_dir(other.path())
        .arg("run")
        .arg(scene("figure8.ron"))
        .args(["--duration", "0.5", "--no-rrd"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(std::fs::read_dir(other.path()).unwrap().next().is_none(), "--no-rrd writes nothing");
}

#[test]
fn a_missing_viewer_costs_one_warning_and_the_run_is_kept() {
    let dir = tempfile::tempdir().unwrap();
    let out = serpens()
        .current_dir(dir.path())
        .arg("run")
        .arg(scene("figure8.ron"))
        .args(["--duration", "0.5", "--connect", "rerun+http://127.0.0.1:9/proxy"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    let warnings: Vec<&str> = err.lines().filter(|l| l.starts_with("warning: ")).collect();
    assert_eq!(
        warnings,
        [
            "warning: no Rerun viewer is listening at rerun+http://127.0.0.1:9/proxy (start one with `rerun`)",
            "warning: recording to runs/figure8.rrd instead"
        ]
    );
    assert!(dir.path().join("runs/figure8.rrd").exists());
}

#[test]
fn bad_recording_targets_exit_2_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    for (args, expected) in [
        (vec!["--rrd", "/no/such/dir/x.rrd"], "error: /no/such/dir/x.rrd: cannot write"),
        (vec!["--rrd", "."], "error: .: is a directory"),
        (vec!["--connect", "http://localhost:9876"], "error: http://localhost:9876: not a viewer URL"),
    ] {
        let out = serpens()
            .current_dir(dir.path())
            .arg("run")
            .arg(scene("figure8.ron"))
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.starts_with(expected), "{args:?}: {err}");
    }
    assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none(), "nothing written");
}

/// A headless Rerun gRPC server (`rerun --serve-grpc`) on a free port, when
/// the viewer's CLI is installed.
fn rerun_server() -> Option<(std::process::Child, String)> {
    let port = std::net::TcpListener::bind("127.0.0.1:0").ok()?.local_addr().ok()?.port();
    // Its own process group: `rerun` from pip is a launcher with the server as its child.
    let child = Command::new("rerun")
        .process_group(0)
        .args(["--serve-grpc", "--port", &port.to_string()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .ok()?;
    let socket = format!("127.0.0.1:{port}");
    for _ in 0..100 {
        if std::net::TcpStream::connect(&socket).is_ok() {
            return Some((child, format!("rerun+http://{socket}/proxy")));
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    None
}

#[test]
fn a_viewer_that_goes_away_mid_run_costs_one_warning() {
    let Some((mut server, url)) = rerun_server() else {
        eprintln!("skipped: no `rerun` executable (pip install rerun-sdk==0.36.3)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run.csv");
    let child = serpens()
        .current_dir(dir.path())
        .arg("run")
        .arg(scene("sidewinding.ron"))
        // Long enough to outlast the viewer on a fast machine (a debug build runs ~20× real time).
        .args(["--duration", "200", "--connect", &url, "--csv"])
        .arg(&csv)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let group = format!("-{}", server.id());
    assert!(Command::new("kill").args(["-KILL", "--", &group]).status().unwrap().success());
    server.wait().unwrap();
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    let warnings: Vec<&str> = err.lines().filter(|l| l.starts_with("warning: ")).collect();
    assert_eq!(warnings.len(), 1, "{err}");
    assert!(warnings[0].contains("went away; the run goes on without it"), "{err}");
    // The results are kept: the whole CSV and the summary.
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 1 + 20001);
    assert!(String::from_utf8_lossy(&out.stdout).contains("mean velocity"));
}

#[test]
fn plot_draws_a_png_of_the_requested_size() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("sw.csv");
    let png = dir.path().join("sw.png");
    let out = serpens()
        .arg("run")
        .arg(scene("sidewinding.ron"))
        .args(["--duration", "4", "--quiet", "--no-rrd", "--csv"])
        .arg(&csv)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let out = serpens()
        .arg("plot")
        .arg(&csv)
        .arg("-o")
        .arg(&png)
        .args(["--width", "1200", "--height", "800"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let size = |at: usize| u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap());
    assert_eq!((size(16), size(20)), (1200, 800), "IHDR width and height");
    assert!(bytes.len() > 20_000, "a drawn figure, not a blank one: {} bytes", bytes.len());
    // A file that is not a run's CSV: exit 2, where and what, no PNG.
    std::fs::write(dir.path().join("bad.csv"), "t,a\n0,1\n1,x\n").unwrap();
    let bad_png = dir.path().join("bad.png");
    let out = serpens().arg("plot").arg(dir.path().join("bad.csv")).arg("-o").arg(&bad_png).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(err.contains("bad.csv: line 3, column 2 (`a`): `x` is not a number"), "{err}");
    assert!(!bad_png.exists());
}

#[test]
fn plot_draws_one_robot_of_a_run_of_several() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("two.csv");
    let run = serpens()
        .arg("run")
        .arg(scene("two_snakes.ron"))
        .args(["--duration", "2", "--quiet", "--no-rrd", "--csv"])
        .arg(&csv)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(0));
    let plot = |robot: &[&str], png: &Path| {
        serpens().arg("plot").arg(&csv).arg("-o").arg(png).args(robot).output().unwrap()
    };
    let png = dir.path().join("roller.png");
    let out = plot(&["--robot", "roller"], &png);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::read(&png).unwrap().len() > 20_000, "a drawn figure");
    let first = dir.path().join("first.png");
    let out = plot(&[], &first);
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("plotting robot `sidewinder` of sidewinder, roller")
    );
    let missing = dir.path().join("missing.png");
    let out = plot(&["--robot", "eel"], &missing);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no robot `eel` in the run (its robots: sidewinder, roller)"), "{err}");
    assert!(!missing.exists());
}

/// The network graph: one node per neuron, one edge per coupling and per
/// actuation (counted in the world), and a label node per coupling pair.
#[test]
fn the_recording_holds_the_network_as_a_graph() {
    let scene = Scene::load(scene("sidewinding.ron")).unwrap();
    let (mut sim, storage) = recorded_to_memory(&scene, true, |p| p.sample_hz(50.0));
    sim.step().unwrap();
    let world = sim.world_mut();
    let neurons = world.query::<&serpens::cpg::Phase>().iter(world).count();
    let motoneurons = world.query::<&serpens::cpg::DrivenBy>().iter(world).count();
    let couplings: usize = world.query::<&serpens::cpg::Couplings>().iter(world).map(|c| c.0.len()).sum();
    sim.finish_recording().unwrap();
    let c = contents(storage.take());
    assert_eq!((neurons, motoneurons), (14, 12));
    let ids = &c.node_ids["/cpg/graph"];
    let (neuron_ids, labels): (Vec<&String>, Vec<&String>) = ids.iter().partition(|id| !id.starts_with('w'));
    assert_eq!(neuron_ids.len(), neurons + motoneurons);
    for id in ["rgl.pitch", "rgl.yaw", "pgl.pitch.0", "pgl.yaw.5", "mnl.pitch.0", "mnl.yaw.5"] {
        assert!(ids.iter().any(|i| i == id), "{id} in {ids:?}");
    }
    let edges = c.static_instances[&("/cpg/graph".to_string(), "GraphEdges:edges".to_string())];
    assert_eq!(edges, couplings + motoneurons);
    // Mutual couplings with opposite biases share a label: the RGL pair, and
    // each unit's chain of 6 (5 pairs); each unit's drive has its own.
    assert_eq!(labels.len(), 1 + 2 * (5 + 1), "{labels:?}");
}

/// The graph's coupling labels are logged at the first sample and again only
/// when a coupling's label text changes (during a transition of its bias).
#[test]
fn graph_labels_follow_a_transition_and_only_then() {
    let labels = |c: &Contents| rows(c, "/cpg/graph", "GraphNodes:labels");
    let steady = memory_run("sidewinding.ron", 4.0, 25.0);
    assert_eq!(labels(&steady), 1, "no coupling changes: the first sample's labels only");
    // Lags and the pitch–yaw bias move from rolling's to sidewinding's around 8.5–11.5 s.
    let transition = memory_run("rolling_to_sidewinding.ron", 12.0, 25.0);
    let graph_samples = (12.0 * 25.0 / 3.0) as usize + 1; // every 3rd sample at 25 Hz
    assert!(labels(&transition) >= 3, "labels follow the biases: {}", labels(&transition));
    assert!(labels(&transition) < graph_samples / 2, "only while they move: {}", labels(&transition));
}

/// `--contacts`: every sample holds the links' contact points and the forces
/// on them; together they carry the robot's weight.
#[test]
fn contacts_are_recorded_with_forces_that_carry_the_robot() {
    let scene = Scene::load(scene("sidewinding.ron")).unwrap();
    let (mut sim, storage) = recorded_to_memory(&scene, true, |p| p.sample_hz(50.0).with_contacts(true));
    for _ in 0..240 {
        sim.step().unwrap();
    }
    sim.finish_recording().unwrap();
    let messages = storage.take();
    let c = contents(messages.iter().cloned());
    assert_eq!(rows(&c, "/robot/contacts", "Arrows3D:vectors"), 51, "one row per sample, 1 s at 50 Hz");
    let points = c.instances[&("/robot/contacts".to_string(), "Arrows3D:origins".to_string())];
    assert!(points > 51 * 4, "{points} contact points in 51 samples");
    // The vertical components of the last sample's forces sum to about m·g.
    let mut last: Option<Vec<f32>> = None;
    for msg in messages {
        let LogMsg::ArrowMsg(store, arrow) = msg else { continue };
        if store.kind() != StoreKind::Recording {
            continue;
        }
        let chunk = Chunk::from_arrow_msg(&arrow).unwrap();
        if chunk.entity_path().to_string() != "/robot/contacts" || chunk.is_static() {
            continue;
        }
        let vectors = chunk.components().get_array("Arrows3D:vectors".into()).unwrap();
        let rows = vectors.len();
        let row = vectors.value(rows - 1);
        let xyz = row.as_any().downcast_ref::<FixedSizeListArray>().unwrap();
        let z: Vec<f32> = (0..xyz.len())
            .map(|i| {
                let v = xyz.value(i);
                v.as_any().downcast_ref::<Float32Array>().unwrap().value(2)
            })
            .collect();
        last = Some(z);
    }
    let weight = 9.81 * scene.body().link.mass * scene.body().link_count() as f64;
    let lift: f64 = last.unwrap().iter().map(|&z| z as f64 / 0.02).sum();
    assert!(
        (lift - weight).abs() < 0.35 * weight,
        "contact forces lift {lift} N, the robot weighs {weight} N"
    );
}

/// A network too large to read as a graph is recorded without one (and its
/// layout has no graph view), everything else as usual.
#[test]
fn a_network_of_thousands_of_neurons_is_recorded_without_a_graph() {
    let text = r#"( simulation: (physics: false), units: [(name: "long", axis: Yaw, joints: 1100)] )"#;
    let scene = Scene::parse(text, "long.ron").unwrap();
    let (mut sim, storage) = recorded_to_memory(&scene, false, |p| p.sample_hz(50.0));
    sim.step().unwrap();
    sim.finish_recording().unwrap();
    let c = contents(storage.take());
    assert!(c.node_ids.is_empty(), "2201 neurons: no graph");
    assert_eq!(
        (rows(&c, "/cpg/pgl/long/output", "Scalars:scalars"), values(&c, "/cpg/pgl/long/output")),
        (1, 1100)
    );
    assert!(serpens::telemetry::MAX_GRAPH_NEURONS < 2201);
}

/// A user reads a recording back by name with the Rerun SDK's own reader
/// (`tests/read_back.py`: `rerun.experimental.RrdReader`, a DataFusion frame
/// per entity): every joint's command series, named `U.k` in its unit's
/// entity `cpg/out/U`, equals the CSV's column `out.U.k` sample for sample.
/// Needs Python with `rerun-sdk[datafusion]` (`.ci/run` installs it and sets
/// `SERPENS_REQUIRE_RERUN_SDK=1`, which makes its absence a failure).
#[test]
fn a_recording_reads_back_by_name_with_the_rerun_sdk_and_equals_the_csv() {
    let probe = Command::new("python3").args(["-c", "import rerun.experimental, datafusion"]).output();
    if !probe.is_ok_and(|o| o.status.success()) {
        assert!(
            std::env::var_os("SERPENS_REQUIRE_RERUN_SDK").is_none(),
            "SERPENS_REQUIRE_RERUN_SDK is set but Python's `rerun-sdk[datafusion]` cannot be imported"
        );
        eprintln!("skipped: Python's rerun-sdk[datafusion] is not installed");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (rrd, csv) = (dir.path().join("run.rrd"), dir.path().join("run.csv"));
    let run = serpens()
        .arg("run")
        .arg(scene("sidewinding.ron"))
        .args(["--duration", "3", "--quiet", "--rrd"])
        .arg(&rrd)
        .arg("--csv")
        .arg(&csv)
        .status()
        .unwrap();
    assert!(run.success());
    let out = Command::new("python3")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/read_back.py"))
        .args([&rrd, &csv])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    for unit in ["pitch", "yaw"] {
        assert!(
            stdout.contains(&format!("{unit}: 6 command series, 301 samples each, equal to the CSV's")),
            "{stdout}"
        );
    }
}

/// The entity paths the README's table documents (its first column), as
/// patterns: `U` and `NAME` stand for any one part, `i` and `k` for an index.
fn documented_paths() -> Vec<String> {
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let table = readme.split("the recording holds:\n").nth(1).expect("the README's entity table");
    table
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .flat_map(|row| {
            let first = row.split('|').nth(1).unwrap_or_default();
            first.split('`').skip(1).step_by(2).map(String::from).collect::<Vec<_>>()
        })
        .collect()
}

/// Whether `path` (`/a/b/c`, perhaps under a network's name) is an instance of `pattern`.
fn documented_as(path: &str, pattern: &str) -> bool {
    if pattern == "/" {
        return path == "/";
    }
    let parts: Vec<&str> = path.trim_start_matches('/').split('/').collect();
    let wanted: Vec<&str> = pattern.split('/').collect();
    let matches = |parts: &[&str]| {
        parts.len() == wanted.len()
            && parts.iter().zip(&wanted).all(|(p, w)| match *w {
                "U" | "NAME" => !p.is_empty(),
                "i" | "k" => p.parse::<usize>().is_ok(),
                literal => p == &literal,
            })
    };
    matches(&parts) || (!pattern.starts_with("ground") && parts.len() > 1 && matches(&parts[1..]))
}

/// What recordings of the presets (and of one scene with series-elastic
/// joints, steps, a box, a mud patch and a transition) hold is what the README's table says, both
/// ways: every path recorded is documented, every documented path recorded.
#[test]
fn the_readmes_entity_table_is_what_recordings_hold() {
    let documented = documented_paths();
    assert!(documented.len() >= 25, "{documented:?}");
    let sidewinding = std::fs::read_to_string(scene("sidewinding.ron")).unwrap();
    let extras = sidewinding.replace(
        "friction: (coefficient: 0.8),",
        "friction: (coefficient: 0.8), series_elastic: [(stiffness: 20.0, damping: 0.1)],",
    );
    let extras = format!(
        "{}    ground: (surface: Steps(height: 0.02, depth: 0.3, count: 2, start: 1.0), obstacles: [Box(center: (-1.0, 0.0), size: (0.1, 0.1, 0.05))]),\n    media: [(region: Box(min: (1.0, -1.0, -1.0), max: (2.0, 1.0, 0.02)), medium: Mud())],\n    transitions: [(target: Unit(\"yaw\", Amplitude), to: 0.5, start: 0.5, duration: 0.5)],\n)\n",
        extras.trim_end().trim_end_matches(')')
    );
    let mut scenes: Vec<Scene> = [
        "sidewinding.ron",
        "sidewinding_heading_hold.ron",
        "lateral_undulation_torque_feedback.ron",
        "terrain_pegs.ron",
        "terrain_slope.ron",
        "two_snakes.ron",
    ]
    .map(|name| Scene::load(scene(name)).unwrap())
    .into();
    scenes.push(Scene::parse(&extras, "extras.ron").unwrap());
    let mut recorded = std::collections::BTreeSet::new();
    for scene in &scenes {
        let (mut sim, storage) = recorded_to_memory(scene, true, |p| p.sample_hz(10.0).with_contacts(true));
        sim.run(1.5).unwrap();
        sim.finish_recording().unwrap();
        let c = contents(storage.take());
        recorded.extend(c.rows.keys().chain(c.statics.keys()).map(|(path, _)| path.clone()));
    }
    let undocumented: Vec<&String> =
        recorded.iter().filter(|p| !documented.iter().any(|d| documented_as(p, d))).collect();
    assert!(undocumented.is_empty(), "recorded but not in the README's table: {undocumented:?}");
    let unrecorded: Vec<&String> =
        documented.iter().filter(|d| !recorded.iter().any(|p| documented_as(p, d))).collect();
    assert!(unrecorded.is_empty(), "in the README's table but never recorded: {unrecorded:?}");
}

/// Every view of the default blueprint shows entities the recording has.
#[test]
fn the_blueprint_names_only_entities_that_exist() {
    for name in ["sidewinding.ron", "two_snakes.ron", "sidewinding_heading_hold.ron", "three_units.ron"] {
        let c = memory_run(name, 1.0, 10.0);
        assert!(c.view_queries.len() > 10, "{name}: {:?}", c.view_queries);
        for query in &c.view_queries {
            let path = query.trim_start_matches("+ ").trim_end_matches("/**");
            let exists = c
                .rows
                .keys()
                .chain(c.statics.keys())
                .any(|(p, _)| p == path || p.starts_with(&format!("{path}/")));
            assert!(exists, "{name}: the blueprint shows `{query}`, which the recording does not hold");
        }
    }
}
