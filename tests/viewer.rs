//! What the user sees: a short recording rendered by the real Rerun viewer,
//! headless (`xvfb-run … rerun FILE --screenshot-to PNG`, Mesa's software
//! Vulkan driver), and checked from the picture: the robot takes a sensible
//! share of the 3D view, and the network graph is drawn.
//!
//! Needs `rerun` (pip `rerun-sdk==0.36.3`) and `xvfb-run` (Debian `xvfb`,
//! `mesa-vulkan-drivers`); without them the test says so and passes, unless
//! `SERPENS_REQUIRE_VIEWER=1` (CI sets it when the install succeeded). The
//! screenshot is kept as `runs/ci/viewer_sidewinding.png`.

use std::path::Path;
use std::process::Command;

/// The screen and window size the picture is taken at (logical points).
const SIZE: &str = "1600x1000";

fn available(program: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {program}")])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// RGBA pixels and the picture's width and height.
fn read_png(path: &Path) -> (Vec<u8>, usize, usize) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut pixels).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgba, "the viewer writes RGBA");
    pixels.truncate(info.buffer_size());
    (pixels, info.width as usize, info.height as usize)
}

/// The pixels in the box `[x0, y0, x1, y1]` (fractions of the picture)
/// whose colour passes `test`: their share of the box, and how wide they
/// spread (2nd to 98th percentile of their columns) as a share of its width.
fn coverage(
    picture: &(Vec<u8>, usize, usize),
    [x0, y0, x1, y1]: [f64; 4],
    test: impl Fn([u8; 3]) -> bool,
) -> (f64, f64) {
    let (pixels, w, h) = picture;
    let cols = (x0 * *w as f64) as usize..(x1 * *w as f64) as usize;
    let rows = (y0 * *h as f64) as usize..(y1 * *h as f64) as usize;
    let total = cols.len() * rows.len();
    let mut hits: Vec<usize> = rows
        .flat_map(|y| cols.clone().map(move |x| (x, (y * w + x) * 4)))
        .filter(|&(_, i)| test([pixels[i], pixels[i + 1], pixels[i + 2]]))
        .map(|(x, _)| x)
        .collect();
    if hits.is_empty() {
        return (0.0, 0.0);
    }
    hits.sort_unstable();
    let at = |q: f64| hits[((hits.len() - 1) as f64 * q) as usize] as f64;
    (hits.len() as f64 / total as f64, (at(0.98) - at(0.02)) / cols.len() as f64)
}

#[test]
fn the_viewer_shows_the_robot_large_and_the_network_graph() {
    let required = std::env::var("SERPENS_REQUIRE_VIEWER").is_ok_and(|v| v == "1");
    if !(available("rerun") && available("xvfb-run")) {
        assert!(!required, "SERPENS_REQUIRE_VIEWER=1 but `rerun` or `xvfb-run` is missing");
        eprintln!(
            "skipped: needs `rerun` (pip install rerun-sdk==0.36.3) and `xvfb-run` (apt install xvfb mesa-vulkan-drivers)"
        );
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("sidewinding.rrd");
    let run = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .args(["run", "sidewinding", "--duration", "4", "--quiet", "--rrd"])
        .arg(&rrd)
        .status()
        .unwrap();
    assert!(run.success());
    let artifacts = Path::new(env!("CARGO_MANIFEST_DIR")).join("runs/ci");
    std::fs::create_dir_all(&artifacts).unwrap();
    let shot = artifacts.join("viewer_sidewinding.png");
    let _ = std::fs::remove_file(&shot);
    // The viewer exits non-zero after it has written the picture (it tears
    // down while the file is still being read): only the picture counts.
    let out = Command::new("timeout")
        .args(["300", "xvfb-run", "-a", "-s", &format!("-screen 0 {SIZE}x24"), "rerun"])
        .arg(&rrd)
        .args(["--window-size", SIZE, "--screenshot-to"])
        .arg(&shot)
        .env("RERUN_ANALYTICS", "0")
        .output()
        .unwrap();
    if !shot.exists() {
        let log = String::from_utf8_lossy(&out.stderr);
        assert!(!required, "the viewer wrote no screenshot:\n{log}");
        eprintln!("skipped: the viewer could not render here:\n{log}");
        return;
    }
    let picture = read_png(&shot);
    // The layout: the 3D view in the top left (below the top bar), the graph under it.
    let view = [0.0, 0.06, 0.5, 0.55];
    let graph = [0.0, 0.62, 0.5, 0.95];
    // The links are blue (70, 140, 200) and the head orange (230, 120, 40), shaded by the light.
    let link = |[r, g, b]: [u8; 3]| {
        let (r, g, b) = (r as i32, g as i32, b as i32);
        b > 90 && b > r + 45 && g > r + 25 && b > g + 15
    };
    let head = |[r, g, b]: [u8; 3]| {
        let (r, g, b) = (r as i32, g as i32, b as i32);
        r > 150 && r > g + 40 && g > b + 30
    };
    let (area, width) = coverage(&picture, view, |c| link(c) || head(c));
    // Framed on the whole 10 m ground, the 0.91 m robot spanned about 5 % of
    // the view's width, a line two pixels thick.
    // An eye inside a link would fill the view with one.
    assert!(
        area > 0.003 && width > 0.12 && area < 0.3,
        "the robot covers {:.2} % of the 3D view and spans {:.1} % of its width ({})",
        100.0 * area,
        100.0 * width,
        shot.display()
    );
    // The graph: node labels and edges, bright on the dark background.
    let (drawn, spread) = coverage(&picture, graph, |[r, g, b]| r.max(g).max(b) > 110);
    assert!(
        drawn > 0.01 && spread > 0.6,
        "the graph view is {:.2} % drawn ({})",
        100.0 * drawn,
        shot.display()
    );
    eprintln!(
        "robot: {:.2} % of the 3D view, {:.1} % of its width; graph: {:.1} % drawn; screenshot: {}",
        100.0 * area,
        100.0 * width,
        100.0 * drawn,
        shot.display()
    );
}
