//! A seeded virtual sensor run through a plan into a raw time series.
