//! Writing lucent scenes for other renderers, from the same parsed and built scene the renderer
//! uses.

pub mod mitsuba;
