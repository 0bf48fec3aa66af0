//! `handover learn-dmp` and `handover rollout`: the hand-over DMP from a demonstration.

use std::{path::PathBuf, process::ExitCode};

use clap::{value_parser, Arg, ArgMatches, Command};
use tokio::runtime::Runtime;

use super::{
    args::{count, non_negative, number_arg, positive, usage},
    CmdResult,
};

pub fn commands() -> Vec<Command> {
    vec![Command::new("learn-dmp")
        .about("Learn the hand-over DMP from a demonstration (PoseStamped topic of a bag)")
        .arg(
            Arg::new("bag")
                .long("bag")
                .required(true)
                .value_parser(value_parser!(PathBuf)),
        )
        .arg(
            Arg::new("topic")
                .long("topic")
                .default_value("/mocap/baton"),
        )
        .arg(
            number_arg("start", non_negative(), "segment start (s since the bag start) [default: automatic]")
                .requires("end"),
        )
        .arg(number_arg("end", non_negative(), "segment end (s since the bag start)").requires("start"))
        .arg(
            Arg::new("basis")
                .long("basis")
                .value_parser(count())
                .default_value("50")
                .help("basis functions per dimension"),
        )
        .arg(
            Arg::new("force-topic")
                .long("force-topic")
                .default_value("/wrench/taker")
                .help("wrench topic whose force rise ends the automatic segment"),
        )
        .arg(
            Arg::new("out")
                .short('o')
                .long("output")
                .required(true)
                .value_parser(value_parser!(PathBuf)),
        )
        .arg(
            Arg::new("demo-csv")
                .long("demo-csv")
                .value_parser(value_parser!(PathBuf))
                .help("also write the preprocessed demonstration the DMP learned from (t,x,y,z,qx,qy,qz,qw; DMP frame)"),
        )
        .arg(
            Arg::new("plot")
                .long("plot")
                .value_parser(value_parser!(PathBuf))
                .help("SVG of demonstration vs. reproduction (x, y, z over time, top and side views, speed)"),
        ),
        rollout_command(),
    ]
}

pub fn dispatch(name: &str, a: &ArgMatches, _rt: &Runtime) -> Option<CmdResult> {
    match name {
        "learn-dmp" => Some(learn_dmp(a)),
        "rollout" => Some(rollout(a)),
        _ => None,
    }
}

fn learn_dmp(a: &ArgMatches) -> CmdResult {
    use hsr_handover::{
        skill::demonstration::{learn_from_reader, DemoLearnOptions},
        skill::dmp::{DmpInfo, Provenance},
    };
    let bag = a.get_one::<PathBuf>("bag").ok_or("no bag")?;
    let out = a.get_one::<PathBuf>("out").ok_or("no output")?;
    let segment = match (a.get_one::<f64>("start"), a.get_one::<f64>("end")) {
        (Some(s), Some(e)) if s < e => Some((*s, *e)),
        (Some(s), Some(e)) => return Err(usage(format!("--start {s} must be before --end {e}"))),
        _ => None,
    };
    let opts = DemoLearnOptions {
        topic: a.get_one::<String>("topic").cloned().unwrap_or_default(),
        segment,
        force_topic: a.get_one::<String>("force-topic").cloned(),
        num_basis: *a.get_one::<usize>("basis").unwrap_or(&50),
        ..DemoLearnOptions::default()
    };
    let l = learn_from_reader(&super::bag::open(bag)?, &opts).map_err(|e| e.to_string())?;
    let info = DmpInfo {
        name: "handover".into(),
        frame: "base_footprint (demonstration start at the origin, start-to-end along +x)".into(),
        provenance: Some(Provenance {
            source_bag: Some(bag.display().to_string()),
            topic: Some(opts.topic.clone()),
            segment_start: Some(l.segment.0),
            segment_end: Some(l.segment.1),
            notes: Some(format!(
                "seconds since the bag start, {} segment; duplicates removed, resampled at {} s, zero-phase Butterworth {} Hz; reproduction RMSE {:.2} mm, max {:.2} mm",
                if l.automatic_segment { "automatic (rest to receiver grip)" } else { "explicit" },
                opts.period, opts.cutoff_hz, l.rmse * 1e3, l.max_error * 1e3
            )),
        }),
    };
    l.dmp.save_yaml(out, &info).map_err(|e| e.to_string())?;
    println!(
        "segment {:.3} .. {:.3} s ({}), {} samples, {} basis functions",
        l.segment.0,
        l.segment.1,
        if l.automatic_segment {
            "automatic"
        } else {
            "explicit"
        },
        l.demo.t.len(),
        opts.num_basis
    );
    println!(
        "reproduction RMSE {:.2} mm, max error {:.2} mm",
        l.rmse * 1e3,
        l.max_error * 1e3
    );
    println!(
        "DLJ demonstration {:.2}, reproduction {:.2}",
        l.dlj_demo, l.dlj_reproduction
    );
    println!(
        "SAL demonstration {:.2}, reproduction {:.2}",
        l.sal_demo, l.sal_reproduction
    );
    println!("wrote {}", out.display());
    if let Some(csv) = a.get_one::<PathBuf>("demo-csv") {
        let d = &l.demo;
        let rot = d
            .rot
            .clone()
            .unwrap_or_else(|| vec![nalgebra::UnitQuaternion::identity(); d.t.len()]);
        let poses = Poses {
            t: d.t.clone(),
            pos: d.pos.clone(),
            rot,
        };
        write_pose_csv(csv, None, &poses)?;
        println!("wrote {}", csv.display());
    }
    if let Some(plot) = a.get_one::<PathBuf>("plot") {
        l.save_plot(plot, &format!("{} {}", bag.display(), opts.topic))
            .map_err(|e| e.to_string())?;
        println!("wrote {}", plot.display());
    }
    Ok(ExitCode::SUCCESS)
}

fn rollout_command() -> Command {
    Command::new("rollout")
        .about("Roll a DMP out (t,x,y,z,qx,qy,qz,qw rows); --goals rolls out one trajectory per goal row")
        .allow_negative_numbers(true)
        .arg(Arg::new("dmp").long("dmp").required(true).value_parser(value_parser!(PathBuf)))
        .arg(Arg::new("goal").long("goal").value_parser(parse_vec3).allow_hyphen_values(true).help("goal x,y,z (m) [default: the file's]"))
        .arg(Arg::new("goals").long("goals").value_parser(value_parser!(PathBuf)).conflicts_with("goal").help("CSV of goals, one x,y,z row each (a header row is allowed); output gets a leading `goal` index column"))
        .arg(Arg::new("start").long("start").value_parser(parse_vec3).allow_hyphen_values(true).help("start x,y,z (m) [default: the file's]"))
        .arg(number_arg("tau", positive(), "time constant (s) [default: the file's]"))
        .arg(number_arg("dt", positive(), "time step (s)").default_value("0.01"))
        .arg(number_arg("duration", positive(), "roll-out length (s) [default: tau]"))
        .arg(Arg::new("independent").long("independent").action(clap::ArgAction::SetTrue).help("integrate each goal from scratch instead of evaluating the batch's roll-out as an affine function of the goal (the same file; for benchmarking)"))
        .arg(Arg::new("position-only").long("position-only").action(clap::ArgAction::SetTrue).help("drop the orientation part (the quaternion columns stay at the start orientation)"))
        .arg(Arg::new("out").short('o').long("output").required(true).value_parser(value_parser!(PathBuf)).help("CSV file, or NumPy array if it ends in .npy (float64, the same columns, no header row)"))
}

fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>().map_err(|e| format!("{x:?}: {e}")))
        .collect::<Result<_, _>>()?;
    match v[..] {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok([x, y, z]),
        [_, _, _] => Err(format!("{s:?} is not finite")),
        _ => Err(format!("{s:?}: expected x,y,z")),
    }
}

/// Reads `x,y,z` goal rows; a first row that is not numeric is a header.
fn read_goals(path: &std::path::Path) -> Result<Vec<nalgebra::Vector3<f64>>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut goals = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        match parse_vec3(line) {
            Ok(g) => goals.push(nalgebra::Vector3::from(g)),
            Err(_) if i == 0 && line.chars().any(|c| c.is_ascii_alphabetic()) => continue,
            Err(e) => return Err(format!("{} line {}: {e}", path.display(), i + 1)),
        }
    }
    if goals.is_empty() {
        return Err(format!("{} has no goal rows", path.display()));
    }
    Ok(goals)
}

fn rollout(a: &ArgMatches) -> CmdResult {
    use hsr_handover::skill::dmp::CartesianDmp;
    let file = a.get_one::<PathBuf>("dmp").ok_or("no DMP")?;
    let out = a.get_one::<PathBuf>("out").ok_or("no output")?;
    let mut start_rot = None;
    let (mut dmp, _) =
        CartesianDmp::load_yaml(file).map_err(|e| format!("{}: {e}", file.display()))?;
    if a.get_flag("position-only") {
        let q0 = dmp.orientation().map(|o| o.start());
        dmp = CartesianDmp::from_position(dmp.position().clone());
        start_rot = q0;
    }
    if let Some(s) = a.get_one::<[f64; 3]>("start") {
        dmp.set_start((*s).into())
            .map_err(|e| format!("--start: {e}"))?;
    }
    if let Some(t) = a.get_one::<f64>("tau") {
        dmp.set_tau(*t).map_err(|e| format!("--tau: {e}"))?;
    }
    let dt = *a.get_one::<f64>("dt").ok_or("no dt")?;
    let duration = a.get_one::<f64>("duration").copied().unwrap_or(dmp.tau());
    if duration < dt {
        return Err(usage(format!(
            "--duration {duration} must be at least one step (--dt {dt})"
        )));
    }
    let goals = match (a.get_one::<[f64; 3]>("goal"), a.get_one::<PathBuf>("goals")) {
        (Some(g), _) => vec![(*g).into()],
        (None, Some(p)) => read_goals(p)?,
        (None, None) => vec![dmp.goal()],
    };
    let batch = a.contains_id("goals");
    let q0 = dmp
        .orientation()
        .map(|o| o.start())
        .or(start_rot)
        .unwrap_or_else(nalgebra::UnitQuaternion::identity);
    // Roll every goal out first (timed without the file writing), then write the file.
    // A batch (--goals) evaluates the position roll-out as an affine function of the goal
    // and rolls the orientation (independent of the position goal) out once;
    // --independent rolls each goal out from scratch, as a single goal is.
    let t0 = std::time::Instant::now();
    let poses = if a.get_flag("independent") || !batch {
        let mut poses = Poses::default();
        for (i, g) in goals.iter().enumerate() {
            dmp.set_goal(*g).map_err(|e| format!("goal {i}: {e}"))?;
            let tr = dmp
                .rollout_for(dt, duration)
                .map_err(|e| format!("goal {i}: {e}"))?;
            poses.pos.extend(&tr.pos);
            match &tr.rot {
                Some(r) => poses.rot.extend(r),
                None => poses.rot.extend(std::iter::repeat_n(q0, tr.len())),
            }
            poses.t = tr.t;
        }
        poses
    } else {
        // the goals are finite: parse_vec3 refuses anything else
        let map = dmp
            .position()
            .affine_rollout(dt, duration)
            .map_err(|e| e.to_string())?;
        let mut pos = Vec::with_capacity(goals.len() * map.len());
        for g in &goals {
            map.positions_into(g, &mut pos);
        }
        let rot = match dmp.orientation() {
            Some(o) => o.rollout_for(dt, duration).map_err(|e| e.to_string())?.rot,
            None => vec![q0; map.len()],
        };
        Poses {
            t: map.t().to_vec(),
            pos,
            rot,
        }
    };
    let elapsed = t0.elapsed().as_secs_f64();
    if out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npy"))
    {
        write_pose_npy(out, batch, &poses)?;
    } else {
        write_pose_csv(out, batch.then_some("goal"), &poses)?;
    }
    let steps = poses.t.len();
    eprintln!(
        "rolled out {} trajectories of {} steps ({}orientation) in {:.3} ms: {:.0} roll-outs/s; wrote {}",
        goals.len(),
        steps,
        if dmp.orientation().is_some() { "with " } else { "no " },
        elapsed * 1e3,
        goals.len() as f64 / elapsed.max(1e-12),
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// Poses of one or more trajectories on the same sample times: `pos.len() / t.len()`
/// trajectories one after the other; the orientation per sample (`rot.len() == t.len()`,
/// shared by all of them) or per pose.
#[derive(Default)]
struct Poses {
    t: Vec<f64>,
    pos: Vec<nalgebra::Vector3<f64>>,
    rot: Vec<nalgebra::UnitQuaternion<f64>>,
}

impl Poses {
    /// Whether the orientation is one per sample time, shared by the trajectories.
    fn shared_rot(&self) -> bool {
        self.rot.len() == self.t.len()
    }
    fn check(&self) -> Result<(), String> {
        let (m, n) = (self.t.len(), self.pos.len());
        if m == 0 || n % m != 0 || !(self.shared_rot() || self.rot.len() == n) {
            return Err(format!(
                "inconsistent poses: {m} times, {n} positions, {} orientations",
                self.rot.len()
            ));
        }
        Ok(())
    }
}

/// The first `.1` values of `.0` (a row without allocating).
struct Row([f64; 9], usize);

impl AsRef<[f64]> for Row {
    fn as_ref(&self) -> &[f64] {
        &self.0[..self.1]
    }
}

/// Writes the rows of [`write_pose_csv`] as an `n × (8 or 9)` float64 NumPy array.
fn write_pose_npy(path: &std::path::Path, indexed: bool, p: &Poses) -> Result<(), String> {
    use std::io::Write;
    p.check()?;
    let io = |e: std::io::Error| format!("cannot write {}: {e}", path.display());
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
    let (m, shared) = (p.t.len(), p.shared_rot());
    let cols = if indexed { 9 } else { 8 };
    let rows = p.pos.iter().enumerate().map(|(j, y)| {
        let (i, k) = (j / m, j % m);
        let q = p.rot[if shared { k } else { j }];
        let mut r = [0.0; 9];
        let v = [p.t[k], y.x, y.y, y.z, q.i, q.j, q.k, q.w];
        if indexed {
            r[0] = i as f64;
            r[1..].copy_from_slice(&v);
        } else {
            r[..8].copy_from_slice(&v);
        }
        Row(r, cols)
    });
    hsr_handover::io::npy::write_f64(&mut w, p.pos.len(), cols, rows).map_err(io)?;
    w.flush().map_err(io)
}

/// Writes `[index,]t,x,y,z,qx,qy,qz,qw` rows, one per pose; the index column (named
/// `index_name`) numbers the trajectories. Times have 4 decimals, the rest 6.
fn write_pose_csv(
    path: &std::path::Path,
    index_name: Option<&str>,
    p: &Poses,
) -> Result<(), String> {
    use hsr_handover::io::csv::{push_fixed, push_u64};
    use std::io::Write;
    p.check()?;
    let io = |e: std::io::Error| format!("cannot write {}: {e}", path.display());
    let mut w = std::fs::File::create(path).map_err(io)?;
    let (m, shared) = (p.t.len(), p.shared_rot());
    let push_q = |out: &mut Vec<u8>, q: &nalgebra::UnitQuaternion<f64>| {
        for v in [q.i, q.j, q.k, q.w] {
            out.push(b',');
            push_fixed(out, v, 6);
        }
    };
    // The time (and a shared orientation) of a sample is the same text in every
    // trajectory: format it once per sample, as `t,` and `,qx,qy,qz,qw\n`.
    let mut text = Vec::with_capacity(m * 64);
    let mut spans = Vec::with_capacity(m);
    for k in 0..m {
        let a = text.len();
        push_fixed(&mut text, p.t[k], 4);
        text.push(b',');
        let b = text.len();
        if shared {
            push_q(&mut text, &p.rot[k]);
            text.push(b'\n');
        }
        spans.push((a, b, text.len()));
    }
    let mut buf = Vec::with_capacity(1 << 17);
    if let Some(n) = index_name {
        buf.extend_from_slice(n.as_bytes());
        buf.push(b',');
    }
    buf.extend_from_slice(b"t,x,y,z,qx,qy,qz,qw\n");
    for (j, y) in p.pos.iter().enumerate() {
        let (i, k) = (j / m, j % m);
        let (a, b, c) = spans[k];
        if index_name.is_some() {
            push_u64(&mut buf, i as u64);
            buf.push(b',');
        }
        buf.extend_from_slice(&text[a..b]);
        push_fixed(&mut buf, y.x, 6);
        for v in [y.y, y.z] {
            buf.push(b',');
            push_fixed(&mut buf, v, 6);
        }
        if shared {
            buf.extend_from_slice(&text[b..c]);
        } else {
            push_q(&mut buf, &p.rot[j]);
            buf.push(b'\n');
        }
        if buf.len() >= 1 << 16 {
            w.write_all(&buf).map_err(io)?;
            buf.clear();
        }
    }
    w.write_all(&buf).map_err(io)
}
