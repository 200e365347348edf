//! Tests of `src/report/plot.rs` (`deltatwin::report::plot`).

/// The unit tests of `src/report/plot.rs`, moved here so that the crate's tests are one binary
/// (issue 11); they use its public API.
mod unit {
    use deltatwin::report::plot::*;

    #[test]
    fn tick_labels_are_readable() {
        assert_eq!(tick_label(1.0, AxisScale::Log), "10");
        assert_eq!(tick_label(2.0, AxisScale::Log), "100");
        assert_eq!(tick_label(0.5, AxisScale::Linear), "0.5");
        assert_eq!(tick_label(12.345, AxisScale::Linear), "12.3");
        assert_eq!(tick_label(0.0, AxisScale::Linear), "0");
    }

    #[test]
    fn renders_a_png_with_log_axes_and_legend() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.png");
        let series = |name: &str, k: f64| Series {
            name: name.into(),
            points: (1..100)
                .map(|i| (i as f64, k * (i as f64).sqrt()))
                .collect(),
            color: None,
        };
        let fig = Figure {
            title: "test".into(),
            rows: 1,
            cols: 2,
            panels: vec![
                Panel {
                    title: "log-log".into(),
                    x_label: "f [Hz]".into(),
                    y_label: "|T|".into(),
                    x_scale: AxisScale::Log,
                    y_scale: AxisScale::Log,
                    series: vec![series("a", 1.0), series("b", 2.0)],
                    ..Default::default()
                },
                Panel {
                    title: "lin".into(),
                    series: vec![series("c", -1.0)],
                    ..Default::default()
                },
            ],
            width_px: 400,
            height_px: 200,
        };
        render_png(&fig, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let img = image::load_from_memory(&bytes).unwrap();
        assert_eq!((img.width(), img.height()), (400, 200));
        // Deterministic: the same figure gives the same bytes.
        assert_eq!(render_png_bytes(&fig).unwrap(), bytes);
        // Atomic writing leaves nothing but the figure in the directory.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        let bad = Figure {
            rows: 1,
            cols: 1,
            ..fig
        };
        assert!(matches!(
            render_png(&bad, &path),
            Err(PlotError::Layout { .. })
        ));
    }

    #[test]
    fn bar_charts_draw_their_bars() {
        let sheet = Sheet {
            title: "bars".into(),
            rows: 1,
            cols: 1,
            cells: vec![Cell::Bars(BarPanel {
                title: "t".into(),
                categories: vec!["a".into(), "b".into(), "c".into()],
                groups: vec![
                    BarGroup {
                        name: "twin".into(),
                        values: vec![1.0, -0.5, f64::NAN],
                        color: Some((220, 50, 32)),
                    },
                    BarGroup {
                        name: "thesis".into(),
                        values: vec![0.5, 0.2, 0.3],
                        color: None,
                    },
                ],
                ..Default::default()
            })],
            width_px: 300,
            height_px: 200,
        };
        let img = image::load_from_memory(&render_sheet_png(&sheet).unwrap())
            .unwrap()
            .to_rgb8();
        // The red "twin" bars are drawn: a fair number of pure red-ish pixels.
        let red = img.pixels().filter(|p| p.0 == [220, 50, 32]).count();
        assert!(red > 500, "{red} red pixels");
        let empty = Sheet {
            cells: vec![],
            width_px: 0,
            ..sheet
        };
        assert!(matches!(
            render_sheet_png(&empty),
            Err(PlotError::Layout { .. })
        ));
    }
}
