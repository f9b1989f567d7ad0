//! Exporters: SVG plots, the HTML report, the C header, compensated CSV.

pub mod c_header;
pub mod compensated_csv;
pub mod html_report;
pub mod svg;
