/// A run of two units over 2 s, with physics columns.
fn two_units() -> RunTable {
    let mut csv = String::from(
        "t,rgl.a.theta,rgl.b.theta,pgl.a.0.theta,mnl.a.0.y,out.a.0,joint.a.0.angle,joint.a.0.torque,com.x,com.y,com.z,heading\n",
    );
    for i in 0..200 {
        let t = i as f64 * 0.01;
        let lag = 0.8 * (1.0 - (-3.0 * t).exp());
        csv += &format!(
            "{t},{},{},{},{},0,0,{},{},{},0.01,0\n",
            6.0 * t,
            6.0 * t + lag,
            6.0 * t - 0.3,
            (6.0 * t).sin(),
            (3.0 * t).cos(),
            t * 0.1,
            (t * 3.0).sin() * 0.05
        );
    }
    RunTable::parse(&csv).unwrap()
}

/// How many pixel rows the figure's title spans (its dark text, from the top).
fn title_height(png: &[u8]) -> usize {
    let mut reader = png::Decoder::new(std::io::Cursor::new(png)).read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut pixels).unwrap();
    let (w, h) = (info.width as usize, info.height as usize);
    let dark = |y: usize| (w / 4..3 * w / 4).any(|x| pixels[(y * w + x) * 3] < 100);
    // The first block of text rows from the top (a gap of 3 blank rows ends it).
    let first = (0..h).find(|&y| dark(y)).expect("a title");
    let mut last = first;
    while last + 3 < h && (last + 1..=last + 3).any(dark) {
        last += (last + 1..=last + 3).find(|&y| dark(y)).unwrap() - last;
    }
    last - first + 1
}

#[test]
fn text_scales_with_the_figure_and_stays_readable_at_the_smallest() {
    let table = two_units();
    let height = |w, h| title_height(&Figure::new("Sidewinding", w, h).png(&table).unwrap());
    let (small, default, large) = (height(200, 200), height(1600, 1000), height(3200, 2000));
    // "S" and "g" span ascender to descender: about 0.9 of the font size.
    assert!(small >= 11, "title {small} px high at 200 × 200");
    assert!((22..=30).contains(&default), "title {default} px high at 1600 × 1000");
    assert!((2 * default).abs_diff(large) <= 3, "{large} px at 3200 × 2000, {default} at 1600 × 1000");
}

#[test]
fn an_svg_figure_parses_and_holds_its_text() {
    let mut figure = Figure::new("two units", 900, 600);
    figure.panels = PanelKind::parse_list("layers,phases,com").unwrap();
    let svg = figure.svg(&two_units()).unwrap();
    let doc = roxmltree::Document::parse(&svg).expect("well-formed SVG");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    let texts: Vec<&str> =
        doc.descendants().filter(|n| n.has_tag_name("text")).filter_map(|n| n.text()).collect();
    for expected in ["two units", "RGL and PGL outputs ψ = sin θ", "COM trajectory (top view)", "θ_b − θ_a"]
    {
        assert!(texts.iter().any(|t| t.contains(expected)), "{expected} in {texts:?}");
    }
}

#[test]
fn transition_windows_are_shaded_and_biases_dashed() {
    let mut figure = Figure::new("t", 800, 500);
    figure.panels = vec![PanelKind::Phases];
    let plain = figure.png(&two_units()).unwrap();
    figure.windows = vec![(0.5, 1.0)];
    figure.phase_pairs = vec![PhasePair { a: "a".into(), b: "b".into(), bias: vec![(0.0, 0.8), (2.0, 0.8)] }];
    let marked = figure.png(&two_units()).unwrap();
    let shade = |png: &[u8]| {
        let mut reader = png::Decoder::new(std::io::Cursor::new(png)).read_info().unwrap();
        let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
        reader.next_frame(&mut pixels).unwrap();
        pixels
            .chunks(3)
            .filter(|p| p[0] == 255 && (228..=240).contains(&p[1]) && (195..=215).contains(&p[2]))
            .count()
    };
    assert_eq!(shade(&plain), 0);
    // A quarter of the time axis of a 800 × 500 panel.
    assert!(shade(&marked) > 20_000, "{} shaded pixels", shade(&marked));
    let svg = figure.svg(&two_units()).unwrap();
    assert!(svg.contains("ϕ a–b"), "the bias has a legend entry");
}

#[test]
fn ticks_never_read_minus_zero_and_phases_wrap() {
    assert_eq!(tick(-0.0, 0.1), "0");
    assert_eq!(tick(-0.0004, 0.1), "0");
    assert_eq!(tick(0.25, 0.05), "0.25");
    assert_eq!(tick(-1.5, 0.5), "-1.5");
    assert_eq!(tick(12.0, 2.0), "12");
    assert!((wrap(7.0) - (7.0 - std::f64::consts::TAU)).abs() < 1e-12);
    assert_eq!(wrap(-std::f64::consts::PI), std::f64::consts::PI);
}

#[test]
fn panel_lists_name_the_bad_entry() {
    assert_eq!(PanelKind::parse_list("layers, com").unwrap(), [PanelKind::Layers, PanelKind::Com]);
    let e = PanelKind::parse_list("layers,torque").unwrap_err().to_string();
    assert_eq!(e, "`torque` is not a panel (choose from layers, mnl, torques, phases, com)");
    assert!(PanelKind::parse_list(" , ").is_err());
}

#[test]
fn a_csv_of_several_robots_splits_into_one_table_each() {
    let csv = "t,a.rgl.u.theta,a.com.x,b.rgl.u.theta,b.com.x\n0,0,1,0,5\n1,2,3,4,6\n";
    let table = RunTable::parse(csv).unwrap();
    assert_eq!(table.robots(), ["a", "b"]);
    let b = table.robot("b").unwrap();
    assert_eq!(b.columns, ["t", "rgl.u.theta", "com.x"]);
    assert_eq!(b.column("com.x").unwrap(), [5.0, 6.0]);
    assert_eq!(b.units(), ["u"]);
    assert!(table.robot("c").is_none());
    let one = RunTable::parse("t,rgl.u.theta\n0,0\n1,1\n").unwrap();
    assert!(one.robots().is_empty(), "a run of one robot has no prefixes");
}

use super::*;

#[test]
fn malformed_csv_errors_name_the_line_and_column() {
    assert_eq!(RunTable::parse("").unwrap_err(), PlotError::Csv("empty file: expected a header row".into()));
    assert!(RunTable::parse("x,y\n1,2\n").unwrap_err().to_string().contains("first column is `t`"));
    let e = RunTable::parse("t,rgl.a.theta\n0,0\n1,abc\n").unwrap_err().to_string();
    assert_eq!(e, "line 3, column 2 (`rgl.a.theta`): `abc` is not a number");
    let e = RunTable::parse("t,rgl.a.theta\n0,0\n1\n").unwrap_err().to_string();
    assert_eq!(e, "line 3: 1 values, the header has 2 columns");
    assert!(RunTable::parse("t\n0\n").unwrap_err().to_string().contains("fewer than two rows"));
}

#[test]
fn joint_columns_come_in_joint_order() {
    let t = RunTable::parse("t,mnl.a.1.y,mnl.a.0.y,mnl.ab.0.y,rgl.a.theta\n0,1,0,5,0\n1,1,0,5,0\n").unwrap();
    let cols = t.joint_columns(JointColumn::Output, "a");
    assert_eq!(cols.len(), 2, "mnl.ab.* is another unit");
    assert_eq!((cols[0][0], cols[1][0]), (0.0, 1.0));
    assert_eq!(t.units(), ["a"]);
}

#[test]
fn a_figure_is_a_png_of_the_requested_size() {
    let mut csv = String::from(
        "t,rgl.a.theta,pgl.a.0.theta,mnl.a.0.y,out.a.0,joint.a.0.angle,joint.a.0.torque,com.x,com.y,com.z,heading\n",
    );
    for i in 0..200 {
        let t = i as f64 * 0.01;
        csv += &format!(
            "{t},{},{},{},{},0,{},{},{},0.01,0\n",
            t * 2.0,
            t * 2.0 - 0.3,
            (t * 2.0).sin(),
            t,
            t.cos(),
            t * 0.1,
            (t * 3.0).sin() * 0.05
        );
    }
    let png = render_png(&RunTable::parse(&csv).unwrap(), "test", 900, 700).unwrap();
    let decoder = png::Decoder::new(std::io::Cursor::new(&png));
    let reader = decoder.read_info().unwrap();
    assert_eq!((reader.info().width, reader.info().height), (900, 700));
    assert!(render_png(&RunTable::parse(&csv).unwrap(), "x", 10, 700).is_err());
}
