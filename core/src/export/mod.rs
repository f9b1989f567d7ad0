//! Exporters: SVG plots, the HTML report, the C header, compensated CSV.
