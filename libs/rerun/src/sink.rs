//! Where a stream goes, and the default layout that travels with it.

use std::path::PathBuf;
use std::time::Duration;

use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial2DView, Spatial3DView, Tabs,
    TextDocumentView, TextLogView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::{RecordingStream, RecordingStreamBuilder};

use crate::paths::{self, Frame};
use crate::slices::Plane;
use crate::RerunError;

/// Where a Rerun stream goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RerunSink {
    /// An `.rrd` file (written by the SDK's file sink; complete with its footer once finished).
    File(PathBuf),
    /// A running viewer or `rerun` server over gRPC: `rerun+http://127.0.0.1:9876/proxy`.
    Connect(String),
    /// Starts the `rerun` viewer from `PATH` and streams to it (needs a display: never in tests).
    Spawn,
}

impl std::fmt::Display for RerunSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RerunSink::File(p) => write!(f, "file {}", p.display()),
            RerunSink::Connect(url) => write!(f, "gRPC {url}"),
            RerunSink::Spawn => f.write_str("spawned viewer"),
        }
    }
}

/// The application id of every valvetrack stream.
pub const APPLICATION_ID: &str = "valvetrack";

/// How long [`crate::RunLogger::finish`] waits for the stream to reach its sink.
pub const FLUSH_TIMEOUT: Duration = Duration::from_secs(60);

/// Opens a stream to `sink` with the default layout ([`blueprint`]); `recording_name` names it
/// in the viewer (the case id, for instance).
pub fn open(sink: &RerunSink, recording_name: &str) -> Result<RecordingStream, RerunError> {
    let builder = RecordingStreamBuilder::new(APPLICATION_ID)
        .recording_name(recording_name.to_string())
        .with_blueprint(blueprint());
    let opened = match sink {
        RerunSink::File(path) => builder.save(path),
        RerunSink::Connect(url) => builder.connect_grpc_opts(url.clone()),
        RerunSink::Spawn => builder.spawn(),
    };
    opened.map_err(|e| RerunError::Open { sink: sink.to_string(), message: e.to_string() })
}

fn slices_row(frame: Frame) -> ContainerLike {
    Horizontal::new(Plane::ALL.map(|p| {
        Spatial2DView::new(format!("{} {}", frame.name(), p.name())).with_origin(paths::slice(frame, p)).into()
    }))
    .into()
}

fn strain_view(mode: &str, measure: &str) -> ContainerLike {
    let mesh = paths::strain_mesh(mode, measure);
    Spatial3DView::new(format!("{measure} strain ({mode})"))
        .with_origin(paths::WORLD)
        .with_contents([format!("+ /{mesh}/**")])
        .into()
}

/// Everything at once: top row the FE closure and the three strain maps (exact
/// mode; paper mode in tabs) with their colour bars; middle the open and closed slices with
/// the segmentations; bottom the convergence curves (solver steps in tabs beside), the
/// statistics and the logs. The time
/// panel starts on `iteration` (the curves; the closure animation plays on `frame` / `sim_time`,
/// its last frame is shown on every timeline).
pub fn blueprint() -> Blueprint {
    let closure = Spatial3DView::new("FE closure").with_origin(paths::WORLD).with_contents(["+ /world/fe/**"]);
    let strain_tabs =
        |measure: &str| -> ContainerLike { Tabs::new(paths::MODES.map(|mode| strain_view(mode, measure))).into() };
    let scales = Tabs::new(paths::MODES.map(|mode| {
        Spatial2DView::new(format!("colour scales ({mode})")).with_origin(format!("{}/{mode}", paths::SCALES)).into()
    }));
    let top = Horizontal::new([
        closure.into(),
        strain_tabs("areal"),
        strain_tabs("effective"),
        strain_tabs("magnitude"),
        scales.into(),
    ]);
    let middle = Vertical::new([slices_row(Frame::Open), slices_row(Frame::Closed)]);
    let curves = Horizontal::new([
        TimeSeriesView::new("registration convergence")
            .with_origin(paths::CONVERGENCE)
            .with_contents(["+ /convergence/**", "- /convergence/fe/**"])
            .into(),
        TimeSeriesView::new("FE convergence").with_origin(format!("{}/fe", paths::CONVERGENCE)).into(),
        Tabs::new([
            TimeSeriesView::new("registration steps")
                .with_origin(paths::SOLVER)
                .with_contents(["+ /solver/**", "- /solver/fe/**"])
                .into(),
            TimeSeriesView::new("FE steps").with_origin(format!("{}/fe", paths::SOLVER)).into(),
        ])
        .into(),
    ]);
    let bottom = Horizontal::new([
        curves.into(),
        Tabs::new([
            TextDocumentView::new("strain statistics").with_origin(paths::STATISTICS).into(),
            TextDocumentView::new("report").with_origin(paths::REPORT).into(),
        ])
        .into(),
        TextLogView::new("log").with_origin(paths::LOG).into(),
    ]);
    Blueprint::new(Vertical::new([top.into(), middle.into(), bottom.into()]))
        .with_time_panel(TimePanel::new().with_timeline(paths::ITERATION_TIMELINE).with_state(PanelState::Collapsed))
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
}
