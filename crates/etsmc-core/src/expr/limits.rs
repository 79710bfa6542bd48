//! The size limits of an expression, checked as it is read (lexer) and compiled: one
//! place for the numbers, so that neither stage depends on the other for them.

/// The longest source accepted, in bytes (UTF-8). Checked before anything is read.
pub(crate) const MAX_SOURCE: usize = 1 << 20;
/// The most tokens a source may have (four per operation of the largest program),
/// counted as they are made: a longer source is refused after reading this many.
pub(crate) const MAX_TOKENS: usize = 4 * MAX_CODE;
/// Most instructions in one program (an expression or one slot).
pub(crate) const MAX_CODE: usize = 1 << 16;
