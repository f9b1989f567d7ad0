//! The noise analysis of a log for the page's Noise view: the core's [`NoiseLog`] over the log's
//! bytes, streamed in pieces by the page's worker, the interval chosen as `accelcal noise` chooses it,
//! its JSON (the CLI's `--json`, byte for byte) and the Allan-deviation figures of the core's figure
//! list.

use crate::plots::figures_js;
use crate::{from_js, js_error, to_js};
use accelcal::Error;
use accelcal::export::figures::{FigureSources, figures};
use accelcal::formats::noise_json::write_noise_json;
use accelcal::noise::{NoiseInterval, NoiseLog, channel_names};
use accelcal::raw::reader::RawReader;
use accelcal::session::ReadSettings;
use serde::Deserialize;
use wasm_bindgen::prelude::*;

#[derive(Debug, Default, Deserialize)]
#[serde(rename_all = "camelCase", default, deny_unknown_fields)]
struct NoiseOptionsJs {
    /// The file name the JSON's `source` gives.
    source: String,
    read: ReadSettings,
    /// Every sample (a static log); else the times given, else the longest static interval.
    whole: bool,
    from_s: Option<f64>,
    to_s: Option<f64>,
}

/// The unit written for the log's own channels, which the log does not name (as the CLI writes it).
const LOG_UNIT: &str = "output";

/// The noise analysis of a log read in pieces (the page's worker streams the file through it, so
/// the page never holds the log's bytes whole): [`NoiseSession::push`] each piece in order, then
/// [`NoiseSession::finish`] gives `{json, figures}`, the JSON as `accelcal noise --json` writes it for
/// the same file and options, and the Allan-deviation figures.
#[wasm_bindgen]
#[derive(Debug)]
pub struct NoiseSession {
    reader: RawReader,
    /// `None` once finished.
    log: Option<NoiseLog>,
    source: String,
}

#[wasm_bindgen]
impl NoiseSession {
    #[wasm_bindgen(constructor)]
    pub fn new(
        #[wasm_bindgen(unchecked_param_type = "NoiseOptions")] options: JsValue,
    ) -> Result<NoiseSession, JsError> {
        let options: NoiseOptionsJs = from_js("noise options", options)?;
        let read = options.read.read_options().map_err(js_error)?;
        let interval = NoiseInterval::chosen(options.whole, options.from_s, options.to_s);
        let log = NoiseLog::new(interval, options.read.rate_hz).map_err(js_error)?;
        Ok(NoiseSession { reader: RawReader::new(read), log: Some(log), source: options.source })
    }

    /// The next bytes of the log.
    pub fn push(&mut self, bytes: &[u8]) -> Result<(), JsError> {
        let block = self.reader.push(bytes).map_err(js_error)?;
        self.log_mut()?.push(&block).map_err(js_error)
    }

    /// Ends the log: `{json, figures}`.
    #[wasm_bindgen(unchecked_return_type = "NoiseResult")]
    pub fn finish(&mut self) -> Result<JsValue, JsError> {
        let block = self.reader.finish().map_err(js_error)?;
        self.log_mut()?.push(&block).map_err(js_error)?;
        let header = self
            .reader
            .header()
            .cloned()
            .ok_or_else(|| js_error(Error::data("the reader found no layout")))?;
        let log = self.log.take().ok_or_else(|| js_error(finished()))?;
        let report = log.finish(&self.source, &channel_names(&header), LOG_UNIT, None).map_err(js_error)?;
        let list = figures(&FigureSources { report: None, noise: Some(&report) }, None);
        let result = js_sys::Object::new();
        crate::session::set(&result, "json", write_noise_json(&report).into())?;
        crate::session::set(&result, "figures", to_js(&figures_js(list))?)?;
        Ok(result.into())
    }

    fn log_mut(&mut self) -> Result<&mut NoiseLog, JsError> {
        self.log.as_mut().ok_or_else(|| js_error(finished()))
    }
}

fn finished() -> Error {
    Error::data("the noise analysis already finished")
}

#[wasm_bindgen(typescript_custom_section)]
const NOISE_TYPESCRIPT: &'static str = include_str!("../ts/noise.d.ts");

#[cfg(test)]
#[cfg(not(target_arch = "wasm32"))]
mod tests {
    use accelcal::noise::{NoiseInterval, NoiseLog};
    use accelcal::raw::SampleBlock;
    use std::collections::BTreeSet;

    const TYPESCRIPT: &str = include_str!("../ts/noise.d.ts");

    /// The member names of `interface` in the noise TypeScript (nested object types excluded).
    fn members(interface: &str) -> BTreeSet<String> {
        let start = TYPESCRIPT.find(&format!("export interface {interface} {{")).unwrap();
        let body = &TYPESCRIPT[start..];
        let body = &body[body.find('{').unwrap() + 1..body.find("\n}").unwrap()];
        body.lines()
            .filter(|l| l.starts_with("  ") && !l.starts_with("   "))
            .map(str::trim)
            .filter(|l| !l.starts_with("/**") && !l.starts_with('*') && !l.starts_with('}'))
            .map(|l| l.split([':', '?']).next().unwrap().trim().to_string())
            .collect()
    }

    fn keys(value: &serde_json::Value) -> BTreeSet<String> {
        value.as_object().unwrap().keys().cloned().collect()
    }

    /// The page's `NoiseDocument` names every member of the core's noise JSON, and no other.
    #[test]
    fn the_typescript_names_every_member_of_the_noise_json() {
        let samples: Vec<f64> = (0..4000).map(|i| ((i * 7919) % 1000) as f64 * 1e-3).collect();
        // The whole log through the core's analysis, as `NoiseSession` runs it.
        let mut log = NoiseLog::new(NoiseInterval::Whole, Some(100.0)).unwrap();
        log.push(&SampleBlock {
            channels: [samples.clone(), samples.clone(), samples],
            ..SampleBlock::default()
        })
        .unwrap();
        let report = log.finish("a.csv", &["ux", "uy", "uz"].map(String::from), "V", None).unwrap();
        let terms = &report.channels[0].noise.terms;
        assert!(terms.velocity_random_walk.is_some() && terms.bias_instability.is_some());
        let json: serde_json::Value =
            serde_json::from_str(&accelcal::formats::noise_json::write_noise_json(&report)).unwrap();
        assert_eq!(keys(&json), members("NoiseDocument"));
        let channel = &json["channels"][0];
        assert_eq!(keys(channel), members("NoiseChannelDocument"));
        assert_eq!(keys(&channel["terms"]["velocity_random_walk"]), members("NoiseTermDocument"));
        assert_eq!(keys(&channel["terms"]["bias_instability"]), members("BiasInstabilityDocument"));
        let terms: BTreeSet<String> =
            ["velocity_random_walk", "bias_instability", "rate_random_walk", "fit_chi2", "fit_dof"]
                .map(String::from)
                .into();
        assert_eq!(keys(&channel["terms"]), terms);
    }
}
