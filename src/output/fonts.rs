//! The one font of every picture: DejaVu Sans (crate `dejavu`), registered with plotters as
//! its `sans-serif` family so that text renders the same on every machine, without system fonts.

use std::sync::Once;

/// Register DejaVu Sans as plotters' `sans-serif` font (idempotent).
pub(crate) fn register() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if plotters::style::register_font(
            "sans-serif",
            plotters::style::FontStyle::Normal,
            dejavu::sans::regular(),
        )
        .is_err()
        {
            tracing::warn!("DejaVu Sans could not be registered: pictures will have no text");
        }
    });
}
