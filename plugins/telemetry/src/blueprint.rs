//! The default viewer layout, written as Rerun blueprint archetypes.
//!
//! The SDK's blueprint builder has no way to set a view's properties (the
//! 3D eye, the line grid, a plot's legend and axis range, a graph's forces)
//! from Rust, so this module writes the same archetypes the viewer reads —
//! `ContainerBlueprint`, `ViewBlueprint`, `ViewContents`, one archetype per
//! view property under `view/<id>/<Property>` — into a blueprint store and
//! sends it with [`RecordingStream::send_blueprint`]. Ids are fixed (numbered
//! in layout order), so the same run sends the same blueprint.

use rerun::RecordingStream;
use rerun::external::re_log_types::BlueprintActivationCommand;
use rerun::external::re_sdk_types::blueprint::archetypes::{
    ContainerBlueprint, PanelBlueprint, TimePanelBlueprint, ViewBlueprint, ViewContents, ViewportBlueprint,
};
use rerun::external::re_sdk_types::blueprint::components::{
    ActiveTab, AutoViews, ColumnShare, ContainerKind, IncludedContent, PanelState, PlayState,
    QueryExpression, RootContainer, RowShare, TimelineName, ViewClass,
};
use rerun::external::re_sdk_types::{AsComponents, SerializedComponentBatch, datatypes};

/// A piece of the layout: a container of pieces, or a view.
pub(crate) enum Layout {
    /// Side by side, with relative widths (empty: equal).
    Horizontal(Vec<Layout>, Vec<f32>),
    /// Stacked, with relative heights (empty: equal).
    Vertical(Vec<Layout>, Vec<f32>),
    /// One at a time, the first shown.
    Tabs(Vec<Layout>),
    /// A view.
    View(View),
}

/// One view: its class, name, entity query and properties.
pub(crate) struct View {
    class: &'static str,
    name: String,
    contents: Vec<String>,
    properties: Vec<(&'static str, Vec<SerializedComponentBatch>)>,
}

impl View {
    /// A view of `class` (`"3D"`, `"TimeSeries"`, `"Graph"`) showing the
    /// entities that `contents` (query expressions, `+ path/**`) select.
    pub(crate) fn new(class: &'static str, name: impl Into<String>, contents: Vec<String>) -> Self {
        Self { class, name: name.into(), contents, properties: Vec::new() }
    }

    /// Set a view property: `name` is the archetype's name (`"EyeControls3D"`, `"PlotLegend"`, …).
    pub(crate) fn with(mut self, name: &'static str, property: &dyn AsComponents) -> Self {
        self.properties.push((name, property.as_serialized_batches()));
        self
    }
}

/// The 16 bytes of the `n`-th id and their canonical text form.
fn id(n: u128) -> ([u8; 16], String) {
    // A version-4-shaped UUID with a fixed serpens prefix.
    let value = 0x5e5f_e250_0000_4000_8000_0000_0000_0000u128 | n;
    let hex = format!("{value:032x}");
    let text = format!("{}-{}-{}-{}-{}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32]);
    (value.to_be_bytes(), text)
}

/// Writes a layout into a blueprint stream, numbering ids as it goes.
struct Writer<'a> {
    stream: &'a RecordingStream,
    next: u128,
}

impl Writer<'_> {
    /// Log `layout` (children first); its blueprint path and id bytes.
    fn write(&mut self, layout: &Layout) -> rerun::RecordingStreamResult<(String, [u8; 16])> {
        self.next += 1;
        let (bytes, text) = id(self.next);
        let (kind, children, cols, rows) = match layout {
            Layout::View(view) => {
                let path = format!("view/{text}");
                let contents = view.contents.iter().map(|q| QueryExpression(q.clone().into()));
                self.stream.log(format!("{path}/ViewContents"), &ViewContents::new(contents))?;
                let blueprint = ViewBlueprint::new(ViewClass(view.class.into()))
                    .with_display_name(view.name.as_str())
                    .with_space_origin("/");
                self.stream.log(path.as_str(), &blueprint)?;
                for (name, batches) in &view.properties {
                    self.stream.log_serialized_batches(
                        format!("{path}/{name}"),
                        false,
                        batches.iter().cloned(),
                    )?;
                }
                return Ok((path, bytes));
            }
            Layout::Horizontal(c, shares) => (ContainerKind::Horizontal, c, shares.as_slice(), &[][..]),
            Layout::Vertical(c, shares) => (ContainerKind::Vertical, c, &[][..], shares.as_slice()),
            Layout::Tabs(c) => (ContainerKind::Tabs, c, &[][..], &[][..]),
        };
        let mut paths = Vec::new();
        for child in children {
            paths.push(self.write(child)?.0);
        }
        let mut container = ContainerBlueprint::new(kind)
            .with_contents(paths.iter().map(|p| IncludedContent(p.as_str().into())));
        if !cols.is_empty() {
            container = container.with_col_shares(cols.iter().map(|&s| ColumnShare(datatypes::Float32(s))));
        }
        if !rows.is_empty() {
            container = container.with_row_shares(rows.iter().map(|&s| RowShare(datatypes::Float32(s))));
        }
        if kind == ContainerKind::Tabs
            && let Some(first) = paths.first()
        {
            container = container.with_active_tab(ActiveTab(datatypes::EntityPath::from(first.as_str())));
        }
        let path = format!("container/{text}");
        self.stream.log(path.as_str(), &container)?;
        Ok((path, bytes))
    }
}

/// Send `root` (a container) as the recording's blueprint, active and
/// default, with no views added by the viewer's heuristics; the blueprint,
/// selection and time panels start collapsed (the views get the whole window),
/// and the time panel follows the newest data on `timeline` (a live run as
/// it comes in; a finished file at its end).
pub(crate) fn send(
    recording: &RecordingStream,
    root: &Layout,
    timeline: &str,
) -> rerun::RecordingStreamResult<()> {
    let application = recording
        .store_info()
        .map_or_else(|| crate::recording::APPLICATION_ID.into(), |info| info.application_id().clone());
    let (stream, storage) = rerun::RecordingStreamBuilder::new(application)
        .recording_id(rerun::external::re_log_types::RecordingId::random())
        .blueprint()
        .memory()?;
    stream.set_time_sequence("blueprint", 0);
    let (_, root_id) = Writer { stream: &stream, next: 0 }.write(root)?;
    let viewport = ViewportBlueprint::new()
        .with_root_container(RootContainer(datatypes::Uuid { bytes: root_id }))
        .with_auto_views(AutoViews(datatypes::Bool(false)));
    stream.log("viewport", &viewport)?;
    for panel in ["blueprint_panel", "selection_panel"] {
        stream.log(panel, &PanelBlueprint::new().with_state(PanelState::Collapsed))?;
    }
    stream.log(
        "time_panel",
        &TimePanelBlueprint::new()
            .with_state(PanelState::Collapsed)
            .with_timeline(TimelineName(timeline.into()))
            .with_play_state(PlayState::Following),
    )?;
    let messages = storage.take();
    let Some(blueprint_id) = messages.first().map(|m| m.store_id().clone()) else { return Ok(()) };
    recording.send_blueprint(messages, BlueprintActivationCommand::make_active(blueprint_id));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_canonical_uuids_numbered_in_order() {
        let (bytes, text) = id(3);
        assert_eq!(text, "5e5fe250-0000-4000-8000-000000000003");
        assert_eq!(bytes[15], 3);
        assert_eq!(text.len(), 36);
    }
}
