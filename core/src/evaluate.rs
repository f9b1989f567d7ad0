//! Evaluation in the style of the paper's Table 4: compensated input and absolute error per plateau.
