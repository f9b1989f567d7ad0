//! The page's module graph (`web/src/**/*.js`): no import circle, and imports run one way through the
//! layers, leaf utilities ← state ← model ← panels ← controller. Panels do not import one another nor
//! the controller: they call the callbacks the controller registers in `state.js` (`actions`).
//!
//! Only runtime imports count: `import ... from "./x.js"`, `import "./x.js"` and `export ... from
//! "./x.js"` (JSDoc `import("./x.js")` types are erased). The wasm package (`../pkg/...`) is outside
//! `web/src` and is not a node of the graph.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The layers, lowest first. A module imports modules of lower layers; within a layer only where
/// `same_layer` says so (the graph is then still checked for circles).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Layer {
    Leaf,
    State,
    Model,
    Panel,
    Controller,
}

impl Layer {
    fn name(self) -> &'static str {
        match self {
            Layer::Leaf => "leaf utility",
            Layer::State => "state",
            Layer::Model => "model",
            Layer::Panel => "panel",
            Layer::Controller => "controller",
        }
    }

    fn same_layer(self) -> bool {
        self != Layer::Panel
    }
}

/// Each module of `web/src` by its path there. A new module must be placed here.
pub const LAYERS: [(&str, Layer); 30] = [
    ("dom.js", Layer::Leaf),
    ("format.js", Layer::Leaf),
    ("download.js", Layer::Leaf),
    ("tar.js", Layer::Leaf),
    ("units.js", Layer::Leaf),
    ("types.js", Layer::Leaf),
    ("jobs.js", Layer::Leaf),
    ("tabs.js", Layer::Leaf),
    ("state.js", Layer::State),
    ("record.js", Layer::Model),
    ("options.js", Layer::Model),
    ("log-views.js", Layer::Model),
    ("comparison.js", Layer::Model),
    ("figures.js", Layer::Model),
    ("plan-editor.js", Layer::Panel),
    ("storage.js", Layer::Panel),
    ("share.js", Layer::Panel),
    ("exports.js", Layer::Panel),
    ("files.js", Layer::Panel),
    ("views/compare.js", Layer::Panel),
    ("views/detection.js", Layer::Panel),
    ("views/history.js", Layer::Panel),
    ("views/joint.js", Layer::Panel),
    ("views/noise.js", Layer::Panel),
    ("views/plots.js", Layer::Panel),
    ("views/results.js", Layer::Panel),
    ("controller.js", Layer::Controller),
    ("reading.js", Layer::Controller),
    ("example.js", Layer::Controller),
    ("main.js", Layer::Controller),
];

/// A group of modules that import one another, and one circle among them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Circle {
    pub modules: Vec<String>,
    pub path: Vec<String>,
}

/// The modules each module imports, by path relative to the source folder ("views/plots.js").
pub type Graph = BTreeMap<String, Vec<String>>;

/// The relative specifiers of a module's runtime imports, in order.
pub fn import_specifiers(text: &str) -> Vec<String> {
    let mut found = Vec::new();
    let mut statement: Option<String> = None;
    for line in text.lines() {
        let trimmed = line.trim_start();
        if statement.is_none() {
            let opens_import = trimmed.starts_with("import ") || trimmed.starts_with("import{");
            let opens_export = trimmed.starts_with("export {")
                || trimmed.starts_with("export *")
                || trimmed.starts_with("export{");
            if !(opens_import || opens_export) {
                continue;
            }
            statement = Some(String::new());
        }
        let Some(current) = statement.as_mut() else { continue };
        current.push_str(trimmed);
        current.push(' ');
        let ended = trimmed.trim_end().ends_with(';') || quoted_after(current, "from ").is_some();
        if ended {
            let text = statement.take().unwrap_or_default();
            let specifier = quoted_after(&text, "from ").or_else(|| quoted_after(&text, "import "));
            if let Some(specifier) = specifier.filter(|s| s.starts_with('.')) {
                found.push(specifier);
            }
        }
    }
    found
}

/// The string literal right after the last `keyword` in `text`.
fn quoted_after(text: &str, keyword: &str) -> Option<String> {
    let at = text.rfind(keyword)?;
    let rest = text[at + keyword.len()..].trim_start();
    let quote = rest.chars().next().filter(|c| *c == '"' || *c == '\'')?;
    let body = &rest[1..];
    body.find(quote).map(|end| body[..end].to_string())
}

/// `specifier` imported from `module` (both relative to the source folder), normalised; None when it
/// leaves the folder (the wasm package).
fn resolve(module: &str, specifier: &str) -> Option<String> {
    let mut parts: Vec<&str> = module.split('/').collect();
    parts.pop();
    for part in specifier.split('/') {
        match part {
            "." | "" => {}
            ".." => {
                parts.pop()?;
            }
            other => parts.push(other),
        }
    }
    Some(parts.join("/"))
}

/// The graph of the `.js` files under `folder`.
pub fn graph_of(folder: &Path) -> Result<Graph, String> {
    let mut files = Vec::new();
    collect(folder, &mut files)?;
    let mut graph = Graph::new();
    for file in files {
        let name = file
            .strip_prefix(folder)
            .map_err(|e| e.to_string())?
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect::<Vec<_>>()
            .join("/");
        let text =
            std::fs::read_to_string(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))?;
        let imports = import_specifiers(&text).iter().filter_map(|s| resolve(&name, s)).collect();
        graph.insert(name, imports);
    }
    Ok(graph)
}

fn collect(folder: &Path, out: &mut Vec<PathBuf>) -> Result<(), String> {
    let entries = std::fs::read_dir(folder).map_err(|e| format!("cannot list {}: {e}", folder.display()))?;
    for entry in entries {
        let path = entry.map_err(|e| format!("cannot list {}: {e}", folder.display()))?.path();
        if path.is_dir() {
            collect(&path, out)?;
        } else if path.extension().is_some_and(|e| e == "js") {
            out.push(path);
        }
    }
    Ok(())
}

/// One import circle per strongly connected group of modules (Tarjan): the group, and a shortest
/// circle through its first module (that module repeated at the end).
pub fn circles(graph: &Graph) -> Vec<Circle> {
    struct Walk<'a> {
        graph: &'a Graph,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        groups: Vec<Vec<&'a str>>,
    }
    impl<'a> Walk<'a> {
        fn visit(&mut self, node: &'a str) {
            let at = self.index.len();
            self.index.insert(node, at);
            self.low.insert(node, at);
            self.stack.push(node);
            for next in self.graph.get(node).into_iter().flatten() {
                let next = next.as_str();
                if !self.graph.contains_key(next) {
                    continue;
                }
                if !self.index.contains_key(next) {
                    self.visit(next);
                    let low = self.low[node].min(self.low[next]);
                    self.low.insert(node, low);
                } else if self.stack.contains(&next) {
                    let low = self.low[node].min(self.index[next]);
                    self.low.insert(node, low);
                }
            }
            if self.low[node] == self.index[node] {
                let mut group = Vec::new();
                while let Some(top) = self.stack.pop() {
                    group.push(top);
                    if top == node {
                        break;
                    }
                }
                self.groups.push(group);
            }
        }
    }
    let mut walk =
        Walk { graph, index: BTreeMap::new(), low: BTreeMap::new(), stack: Vec::new(), groups: Vec::new() };
    for node in graph.keys() {
        if !walk.index.contains_key(node.as_str()) {
            walk.visit(node);
        }
    }
    let mut found = Vec::new();
    for group in &walk.groups {
        let start = group.iter().min().copied().unwrap_or_default();
        let self_loop = graph.get(start).is_some_and(|n| n.iter().any(|m| m == start));
        if group.len() < 2 && !self_loop {
            continue;
        }
        // A shortest way back to `start` inside the group (breadth first).
        let mut previous: BTreeMap<&str, &str> = BTreeMap::new();
        let mut queue = std::collections::VecDeque::from([start]);
        let mut closing = None;
        while let Some(node) = queue.pop_front() {
            for next in graph.get(node).into_iter().flatten() {
                let next = next.as_str();
                if next == start {
                    closing = Some(node);
                    break;
                }
                if group.contains(&next) && !previous.contains_key(next) {
                    previous.insert(next, node);
                    queue.push_back(next);
                }
            }
            if closing.is_some() {
                break;
            }
        }
        let mut path = vec![start.to_string()];
        let mut node = closing.unwrap_or(start);
        let mut back = Vec::new();
        while node != start {
            back.push(node.to_string());
            node = previous.get(node).copied().unwrap_or(start);
        }
        path.extend(back.into_iter().rev());
        path.push(start.to_string());
        let mut modules: Vec<String> = group.iter().map(|m| m.to_string()).collect();
        modules.sort();
        found.push(Circle { modules, path });
    }
    found
}

/// Each import that breaks the layering, and each module that has no layer.
pub fn layer_breaks(graph: &Graph, layers: &[(&str, Layer)]) -> Vec<String> {
    let layer_of = |name: &str| layers.iter().find(|(n, _)| *n == name).map(|(_, l)| *l);
    let mut breaks = Vec::new();
    for (module, imports) in graph {
        let Some(own) = layer_of(module) else {
            breaks.push(format!("{module}: not placed in a layer (xtask/src/imports.rs, LAYERS)"));
            continue;
        };
        for imported in imports {
            let Some(theirs) = layer_of(imported) else {
                if !graph.contains_key(imported) {
                    breaks.push(format!("{module} imports {imported}, which does not exist"));
                }
                continue;
            };
            let allowed = theirs < own || (theirs == own && own.same_layer());
            if !allowed {
                breaks.push(format!(
                    "{module} ({}) imports {imported} ({}): a {} imports only lower layers{}",
                    own.name(),
                    theirs.name(),
                    own.name(),
                    if own == Layer::Panel { "; call a callback of `actions` instead" } else { "" }
                ));
            }
        }
    }
    breaks
}

/// The check of `cargo xtask test`'s typecheck step on `web/src`.
pub fn check(folder: &Path) -> Result<(), String> {
    let graph = graph_of(folder)?;
    let mut problems: Vec<String> = circles(&graph)
        .iter()
        .map(|c| format!("import circle among {}: {}", c.modules.join(", "), c.path.join(" → ")))
        .collect();
    problems.extend(layer_breaks(&graph, &LAYERS));
    let edges: usize = graph.values().map(Vec::len).sum();
    if problems.is_empty() {
        println!("{} modules, {edges} imports: no circle, every import to a lower layer", graph.len());
        Ok(())
    } else {
        Err(format!("the page's module graph:\n{}", problems.join("\n")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn graph(edges: &[(&str, &[&str])]) -> Graph {
        edges.iter().map(|(m, i)| (m.to_string(), i.iter().map(|s| s.to_string()).collect())).collect()
    }

    #[test]
    fn imports_are_read_from_every_statement_form() {
        let text = "// @ts-check\nimport * as wasm from \"../pkg/accelcal_wasm.js\";\n\
                    import { a,\n  b } from './dom.js';\nimport \"./side.js\";\n\
                    export { c } from \"./format.js\";\n/** @typedef {import(\"./types.js\").X} X */\n\
                    const s = \"import x from './not.js'\";\nexport function f() {}\n";
        assert_eq!(
            import_specifiers(text),
            ["../pkg/accelcal_wasm.js", "./dom.js", "./side.js", "./format.js"]
        );
        assert_eq!(resolve("views/plots.js", "../state.js").as_deref(), Some("state.js"));
        assert_eq!(resolve("views/plots.js", "./compare.js").as_deref(), Some("views/compare.js"));
        assert_eq!(resolve("main.js", "../pkg/accelcal_wasm.js"), None);
    }

    #[test]
    fn a_circle_is_found_and_named() {
        let g =
            graph(&[("a.js", &["b.js"]), ("b.js", &["c.js"]), ("c.js", &["a.js", "d.js"]), ("d.js", &[])]);
        let found = circles(&g);
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].path, ["a.js", "b.js", "c.js", "a.js"]);
        assert_eq!(found[0].modules, ["a.js", "b.js", "c.js"]);
        let g = graph(&[("a.js", &["a.js"]), ("b.js", &["a.js"])]);
        assert_eq!(circles(&g)[0].path, ["a.js", "a.js"]);
        let g = graph(&[("a.js", &["b.js", "c.js"]), ("b.js", &["c.js"]), ("c.js", &[])]);
        assert!(circles(&g).is_empty());
        // Two separate circles are two findings.
        let g = graph(&[("a.js", &["b.js"]), ("b.js", &["a.js"]), ("c.js", &["d.js"]), ("d.js", &["c.js"])]);
        assert_eq!(circles(&g).len(), 2);
    }

    #[test]
    fn an_import_against_the_layers_is_refused() {
        let layers = [
            ("dom.js", Layer::Leaf),
            ("state.js", Layer::State),
            ("views/a.js", Layer::Panel),
            ("views/b.js", Layer::Panel),
            ("controller.js", Layer::Controller),
        ];
        let g = graph(&[
            ("dom.js", &[]),
            ("state.js", &["dom.js"]),
            ("views/a.js", &["state.js", "views/b.js"]),
            ("views/b.js", &["controller.js"]),
            ("controller.js", &["views/a.js", "state.js"]),
            ("new.js", &[]),
        ]);
        let breaks = layer_breaks(&g, &layers);
        assert_eq!(breaks.len(), 3, "{breaks:?}");
        assert!(breaks[0].starts_with("new.js: not placed"), "{breaks:?}");
        assert!(breaks[1].starts_with("views/a.js (panel) imports views/b.js (panel)"), "{breaks:?}");
        assert!(breaks[2].starts_with("views/b.js (panel) imports controller.js (controller)"), "{breaks:?}");
    }

    /// The page as it is: every module placed, no circle, no import against the layers.
    #[test]
    fn the_page_keeps_its_layers() {
        let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("../web/src");
        let graph = graph_of(&folder).unwrap();
        assert!(graph.contains_key("controller.js") && graph.contains_key("views/plots.js"), "{graph:?}");
        check(&folder).unwrap();
    }
}
