//! The layout a recording opens on (a Rerun blueprint sent with every `.rrd`): what a vibration
//! engineer looks at first — the machine in 3D, the target against the measured platform
//! acceleration per axis, the protocol's own result, the thesis comparison — with the per-chain
//! channels one click away in tabs (sliders, links, cardans, edges, payload).
//!
//! Owns the view layout only; the entity paths it names are those the runner logs
//! (`crate::scenario::run::record` and the protocols). Talks to rerun's blueprint API.

use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    BarChartView, Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Horizontal,
    SelectionPanel, Spatial3DView, Tabs, TextDocumentView, TimeSeriesView, Vertical,
};

/// Which protocol's result views the layout shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Protocol {
    /// Pseudo-random multisine (3.2.1): the averaged spectra per axis against the target ±
    /// tolerance, the crosstalk.
    Multisine,
    /// Drive FRF (3.1.2): |H1| and coherence per axis.
    WhiteNoise,
    /// Sine with edge accelerometers (3.2.2a): edge differences and rocking phase per driven
    /// axis, the edge channels.
    Sine,
    /// Stepped sine (3.2.2b): 1X–4X per place and driven axis, the actuator accelerations.
    SteppedSine,
    /// The 2.2 design-force study: the slider forces.
    DesignSets,
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// The layout for `protocol`.
pub fn layout(protocol: Protocol) -> Blueprint {
    let machine = Spatial3DView::new("Machine")
        .with_origin("/")
        .with_contents(["/machine/**", "/payload/**"]);
    let accel = Vertical::new(AXES.map(|a| {
        ContainerLike::from(
            TimeSeriesView::new(format!("Platform {a}: target vs measured, m/s²"))
                .with_contents([format!("/signals/accel/{a}_mps2")]),
        )
    }));
    let top = Horizontal::new([machine.into(), accel.into()]);
    let report = TextDocumentView::new("Thesis vs twin").with_contents(["/report/comparison"]);
    let middle = Horizontal::new([result_views(protocol), report.into()]);
    let channels = Tabs::new([
        series_tab("Sliders", "/signals/slider/**"),
        series_tab("Links", "/signals/link/**"),
        series_tab("Cardans", "/signals/cardan/**"),
        series_tab("Edges", "/signals/edge/**"),
        Spatial3DView::new("Payload")
            .with_origin("/")
            .with_contents(["/payload/**"])
            .into(),
    ]);
    // The side panels collapsed: the views get the room; the time panel stays for scrubbing.
    Blueprint::new(Vertical::new([top.into(), middle.into(), channels.into()]))
        .with_auto_views(false)
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
}

fn series_tab(name: &str, contents: &str) -> ContainerLike {
    TimeSeriesView::new(name).with_contents([contents]).into()
}

/// The protocol's own result, as views.
fn result_views(protocol: Protocol) -> ContainerLike {
    let bars = |title: String, entity: String| -> ContainerLike {
        BarChartView::new(title).with_contents([entity]).into()
    };
    match protocol {
        Protocol::Multisine => Tabs::new(
            AXES.iter()
                .flat_map(|a| {
                    [
                        BarChartView::new(format!(
                            "Spectrum {a} against target ± tolerance, m/s² per line"
                        ))
                        .with_contents([
                            format!("/spectra/platform/accel_{a}_mps2"),
                            format!("/spectra/tolerance/accel_{a}_upper_mps2"),
                            format!("/spectra/tolerance/accel_{a}_lower_mps2"),
                        ])
                        .into(),
                        bars(
                            format!("Target {a}, m/s² per line"),
                            format!("/spectra/target/accel_{a}_mps2"),
                        ),
                    ]
                })
                .chain(AXES.iter().map(|a| {
                    bars(
                        format!("Crosstalk, driven {a}: RMS per axis, % of the target"),
                        format!("/results/crosstalk/driven_{a}/**"),
                    )
                })),
        )
        .with_name("Spectra")
        .into(),
        Protocol::WhiteNoise => Tabs::new(AXES.iter().flat_map(|a| {
            [
                bars(format!("|H1| {a}"), format!("/spectra/frf/h1_modulus_{a}")),
                bars(
                    format!("Coherence {a}"),
                    format!("/spectra/frf/coherence_{a}"),
                ),
            ]
        }))
        .with_name("Drive FRF")
        .into(),
        Protocol::Sine => Tabs::new(
            AXES.iter()
                .flat_map(|a| {
                    [
                        bars(
                            format!("Edge RMS − centre RMS, driven {a}: % vs Hz"),
                            format!("/results/edges/{a}/**"),
                        ),
                        bars(
                            format!(
                                "Rocking, driven {a}: opposite vertical edges' phase, deg vs Hz"
                            ),
                            format!("/results/rocking/{a}/**"),
                        ),
                    ]
                })
                .chain([series_tab("Edge accelerometers, m/s²", "/signals/edge/**")]),
        )
        .with_name("Edges")
        .into(),
        Protocol::SteppedSine => Tabs::new(
            AXES.iter()
                .flat_map(|a| {
                    ["centre", "actuator_1", "actuator_2", "actuator_3"].map(|p| {
                        bars(
                            format!("Harmonics 1X–4X, driven {a}, {p}: per centre 1X vs Hz"),
                            format!("/results/harmonics/{a}/{p}/**"),
                        )
                    })
                })
                .chain([series_tab(
                    "Actuator accelerations, m/s²",
                    "/signals/slider/accel_mps2",
                )]),
        )
        .with_name("Harmonics")
        .into(),
        Protocol::DesignSets => series_tab("Slider forces, N", "/signals/slider/force_n"),
    }
}

/// Send the layout with the recording (active and default when the file is opened).
pub fn send(rec: &rerun::RecordingStream, protocol: Protocol) -> rerun::RecordingStreamResult<()> {
    layout(protocol).send(rec, BlueprintActivation::default())
}
