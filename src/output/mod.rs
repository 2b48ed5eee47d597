//! Output files: written whole or not at all (temporary file in the same folder, then rename),
//! SI units in every column and key name.

mod atomic;
mod figure;
mod folder;
mod signals;
mod svg;

pub use atomic::{check_replaceable, write_atomic, write_set_atomic};
pub use figure::{run_plot_svg, svg_to_png, Chart, Figure, Series};
pub use folder::{is_usage_error, write_folder, write_folder_set};
pub use signals::{catch_signals, interrupted};
