//! bilevel-opt: the upper level (work in progress, see issue 3).
