//! A sweep as a Slurm job array on a one-node cluster this test starts: one
//! array task is preempted with SIGTERM (as Slurm does on preemption or time
//! limit), resubmitted with `--resume`, the shards are merged as the README
//! says, and the table equals the unsharded sweep's byte for byte.
//!
//! Needs Debian's `slurm-wlm` and `munge` and root (`.ci/run` installs them
//! and sets `SERPENS_REQUIRE_SLURM=1`, which turns "cannot start Slurm" into
//! a failure). Elsewhere the test says why it is skipped.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A one-node Slurm cluster: its daemons end with it.
struct Cluster {
    conf: PathBuf,
    daemons: Vec<Child>,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        for d in &mut self.daemons {
            let _ = d.kill();
            let _ = d.wait();
        }
    }
}

fn output(cmd: &mut Command) -> Result<String, String> {
    let out = cmd.output().map_err(|e| format!("{cmd:?}: {e}"))?;
    if !out.status.success() {
        return Err(format!("{cmd:?}: {}", String::from_utf8_lossy(&out.stderr)));
    }
    Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

impl Cluster {
    fn start(dir: &Path) -> Result<Cluster, String> {
        for tool in ["slurmctld", "slurmd", "munged", "sbatch", "squeue", "scancel"] {
            if Command::new("sh")
                .args(["-c", &format!("command -v {tool}")])
                .output()
                .map_or(true, |o| !o.status.success())
            {
                return Err(format!("`{tool}` is not installed (Debian: slurm-wlm, munge)"));
            }
        }
        // munge authenticates every Slurm message: start it unless it runs.
        let munge_ok = || {
            Command::new("sh").args(["-c", "munge -n | unmunge"]).output().is_ok_and(|o| o.status.success())
        };
        if !munge_ok() {
            std::fs::create_dir_all("/run/munge").map_err(|e| format!("/run/munge: {e}"))?;
            let _ = Command::new("chown").args(["munge:munge", "/run/munge"]).status();
            output(Command::new("munged").arg("--force"))?;
            let started = Instant::now();
            while !munge_ok() {
                if started.elapsed() > Duration::from_secs(10) {
                    return Err("munged did not start".into());
                }
                std::thread::sleep(Duration::from_millis(100));
            }
        }
        let host = output(&mut Command::new("hostname"))?;
        for sub in ["state", "spool"] {
            std::fs::create_dir_all(dir.join(sub)).map_err(|e| e.to_string())?;
        }
        let d = dir.display();
        let conf = dir.join("slurm.conf");
        let text = format!(
            "ClusterName=serpens\nSlurmctldHost={host}\nSlurmUser=root\nSlurmdUser=root\n\
             AuthType=auth/munge\nCredType=cred/munge\nSlurmctldPort={}\nSlurmdPort={}\n\
             StateSaveLocation={d}/state\nSlurmdSpoolDir={d}/spool\n\
             SlurmctldPidFile={d}/slurmctld.pid\nSlurmdPidFile={d}/slurmd.pid\n\
             SlurmctldLogFile={d}/slurmctld.log\nSlurmdLogFile={d}/slurmd.log\n\
             ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nSchedulerType=sched/backfill\n\
             SelectType=select/cons_tres\nReturnToService=2\nMpiDefault=none\n\
             JobAcctGatherType=jobacct_gather/none\nAccountingStorageType=accounting_storage/none\n\
             NodeName={host} CPUs=2 State=UNKNOWN\nPartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n",
            free_port(),
            free_port()
        );
        std::fs::write(&conf, text).map_err(|e| e.to_string())?;
        let mut cluster = Cluster { conf: conf.clone(), daemons: Vec::new() };
        for daemon in ["slurmctld", "slurmd"] {
            let child = Command::new(daemon)
                .args(["-D", "-f"])
                .arg(&conf)
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .map_err(|e| format!("{daemon}: {e}"))?;
            cluster.daemons.push(child);
            std::thread::sleep(Duration::from_millis(500));
        }
        let started = Instant::now();
        loop {
            let state = cluster.run(Command::new("sinfo").args(["-h", "-o", "%T"])).unwrap_or_default();
            if state.starts_with("idle") {
                return Ok(cluster);
            }
            if started.elapsed() > Duration::from_secs(30) {
                let log = std::fs::read_to_string(dir.join("slurmctld.log")).unwrap_or_default();
                return Err(format!(
                    "the node did not become idle (sinfo: `{state}`); slurmctld.log:\n{log}"
                ));
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    /// A client command against this cluster.
    fn run(&self, cmd: &mut Command) -> Result<String, String> {
        output(cmd.env("SLURM_CONF", &self.conf))
    }

    /// Wait until `job` (a job or one array task) has left the queue.
    fn wait_gone(&self, job: &str, limit: Duration) {
        let started = Instant::now();
        while !self
            .run(Command::new("squeue").args(["-h", "-j", job, "-o", "%T"]))
            .unwrap_or_default()
            .is_empty()
        {
            assert!(started.elapsed() < limit, "{job} still queued after {limit:?}");
            std::thread::sleep(Duration::from_millis(200));
        }
    }
}

#[test]
fn a_sweep_as_a_slurm_job_array_survives_preemption_and_merges_byte_identical() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cluster = match Cluster::start(d) {
        Ok(c) => c,
        Err(why) if std::env::var_os("SERPENS_REQUIRE_SLURM").is_none() => {
            eprintln!("skipped: Slurm cannot be started here: {why}");
            return;
        }
        Err(why) => panic!("SERPENS_REQUIRE_SLURM is set but Slurm cannot be started: {why}"),
    };
    let serpens = assert_cmd::cargo::cargo_bin("serpens");
    std::fs::copy(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sidewinding.ron"), d.join("s.ron"))
        .unwrap();
    // 24 runs, eight per task.
    let values: Vec<String> = (1..=24).map(|k| format!("{}", 0.05 * k as f64)).collect();
    let sweep = format!(
        r#"(scene: "s.ron", duration: 20.0, axes: [(target: Unit("yaw", Amplitude), values: [{}])])"#,
        values.join(", ")
    );
    std::fs::write(d.join("grid.ron"), sweep).unwrap();
    // The reference: the whole sweep in one process.
    let mut full = Command::new(&serpens);
    full.current_dir(d).args(["sweep", "grid.ron", "--quiet", "--csv", "full.csv"]);
    assert!(full.status().unwrap().success());
    // Three array tasks of eight runs each, every task its own shard.
    let script = format!(
        "#!/bin/sh\n#SBATCH --output={d}/task-%a.out\n#SBATCH --error={d}/task-%a.err\n\
         cd {d}\nexec {} sweep grid.ron --shard ${{SLURM_ARRAY_TASK_ID}}/3 --csv part-${{SLURM_ARRAY_TASK_ID}}.csv --resume --quiet --threads 1\n",
        serpens.display(),
        d = d.display()
    );
    std::fs::write(d.join("job.sh"), script).unwrap();
    let job = cluster
        .run(Command::new("sbatch").args(["--parsable", "--array=0-2"]).arg(d.join("job.sh")))
        .unwrap();
    // Preempt task 0 a few seconds into its shard: some runs done, some not.
    let task0 = format!("{job}_0");
    let started = Instant::now();
    while cluster.run(Command::new("squeue").args(["-h", "-j", &task0, "-o", "%T"])).unwrap_or_default()
        != "RUNNING"
    {
        assert!(started.elapsed() < Duration::from_secs(60), "task 0 never ran");
        std::thread::sleep(Duration::from_millis(100));
    }
    // Once its first row is out (the table streams into a hidden temporary file
    // as runs finish), the task has some runs done and most not, however fast
    // the machine.
    while !rows_written(d, "part-0.csv") {
        assert!(started.elapsed() < Duration::from_secs(300), "task 0 wrote no row");
        std::thread::sleep(Duration::from_millis(50));
    }
    // (scancel may report a failure when the task ends while it is signalled: the
    // task's own message below is what counts.)
    let _ = cluster.run(Command::new("scancel").args(["--full", "--signal=TERM", &task0]));
    cluster.wait_gone(&job, Duration::from_secs(300));
    let err = std::fs::read_to_string(d.join("task-0.err")).unwrap();
    assert!(err.contains("interrupted:") && err.contains("of 8 runs finished"), "task 0: {err}");
    // The scheduler runs it again: the same command continues where it stopped.
    let again =
        cluster.run(Command::new("sbatch").args(["--parsable", "--array=0"]).arg(d.join("job.sh"))).unwrap();
    cluster.wait_gone(&again, Duration::from_secs(300));
    // Merge as the README says.
    let merge = "{ head -n 1 part-0.csv; tail -q -n +2 part-*.csv | sort -t, -k1,1n; } > grid.csv";
    assert!(Command::new("sh").current_dir(d).args(["-c", merge]).status().unwrap().success());
    let (merged, reference) =
        (std::fs::read(d.join("grid.csv")).unwrap(), std::fs::read(d.join("full.csv")).unwrap());
    assert_eq!(String::from_utf8_lossy(&merged), String::from_utf8_lossy(&reference));
}

/// Whether the table `name` in `dir`, finished or still in its hidden
/// temporary file, holds at least one whole row after its header.
fn rows_written(dir: &Path, name: &str) -> bool {
    std::fs::read_dir(dir).unwrap().filter_map(|e| e.ok()).any(|e| {
        let file = e.file_name().to_string_lossy().into_owned();
        let ours = file == name || file.starts_with(&format!(".{name}.partial-"));
        ours && std::fs::read_to_string(e.path()).is_ok_and(|t| t.matches('\n').count() >= 2)
    })
}
