//! One module per subcommand.

pub mod beat;
pub mod casa;
pub mod cell;
pub mod fit_head;
pub mod image_io;
pub mod mesh;
pub mod presets;
pub mod render;
pub mod resistance;
pub mod run;
pub mod run_config;
pub mod ssim;
pub mod study;
pub mod sweep;
pub mod view;
