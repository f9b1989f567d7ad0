// @ts-check
// accelcal page entry: the code lives in src/ (one ES module per panel and view, typed with JSDoc
// against the wasm crate's generated .d.ts and checked by `tsc --noEmit` in `cargo xtask test`).

import { main } from "./src/main.js";

main();
