//! The layout a recording opens with.

use crate::paths::{
    BARS, EVENTS, MODEL, PLOT_ANGLES, PLOT_CONFIGS, PLOT_ERRORS, PLOT_ESTIMATE, PLOT_LOADS,
    PLOT_MOTORS, PLOT_TENSIONS, WORLD,
};
use crate::SIM_TIME;
use rerun::blueprint::components::{PanelState, PlayState};
use rerun::blueprint::{
    Blueprint, BlueprintPanel, Horizontal, SelectionPanel, Spatial3DView, StateTimelineView, Tabs,
    TextDocumentView, TextLogView, TimePanel, TimeSeriesView, Vertical,
};

/// The layout a recording opens with: the 3D scene and the event log on the left; angles, errors,
/// motor commands, tensions and the configuration bars on the right (Figs. 5–8 a–c).
pub fn blueprint() -> Blueprint {
    Blueprint::new(Horizontal::new([left().into(), right().into()]).with_column_shares([1.0, 1.1]))
        .with_auto_views(false)
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
        .with_time_panel(
            TimePanel::new()
                .with_timeline(SIM_TIME)
                .with_play_state(PlayState::Following),
        )
}

/// The left column: the 3D scene above tabs of the event log and the model's description.
fn left() -> Vertical {
    Vertical::new([
        Spatial3DView::new("LSMS-L35 ({G}: north-east-down)")
            .with_origin(WORLD)
            .into(),
        Tabs::new([
            TextLogView::new("events").with_origin(EVENTS).into(),
            TextDocumentView::new("model").with_origin(MODEL).into(),
        ])
        .into(),
    ])
    .with_row_shares([3.0, 1.0])
}

/// The right column: the plots of Figs. 5–8 (a)–(c), tensions and configurations, the bars.
fn right() -> Vertical {
    Vertical::new([
        TimeSeriesView::new("(a) joint angles θ, θ_d [deg]")
            .with_origin(PLOT_ANGLES)
            .into(),
        TimeSeriesView::new("(b) errors e = θ − θ_d [deg]")
            .with_origin(PLOT_ERRORS)
            .into(),
        TimeSeriesView::new("(c) motor commands ω_c, speeds ω [rad/s]")
            .with_origin(PLOT_MOTORS)
            .into(),
        Tabs::new([
            TimeSeriesView::new("cable tensions [N]")
                .with_origin(PLOT_TENSIONS)
                .into(),
            TimeSeriesView::new("configurations (0=a 1=b 2=c)")
                .with_origin(PLOT_CONFIGS)
                .into(),
            TimeSeriesView::new("estimate: θ̂ − θ, θ_sensed − θ, ±2σ [deg]")
                .with_origin(PLOT_ESTIMATE)
                .into(),
            TimeSeriesView::new("loads on the structure [N, N m]")
                .with_origin(PLOT_LOADS)
                .into(),
        ])
        .into(),
        StateTimelineView::new("spreader configurations (believed / filter / plant)")
            .with_origin(BARS)
            .into(),
    ])
    .with_row_shares([1.0, 1.0, 1.0, 0.8, 0.6])
}
