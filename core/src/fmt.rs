//! Logging shim: routes the crate's internal log macros to defmt when the `defmt` feature is on,
//! and to nothing otherwise. The library never picks a defmt encoding or a global logger.
#![allow(unused_macros)]

macro_rules! trace {
    ($($arg:tt)*) => {{
        #[cfg(feature = "defmt")]
        ::defmt::trace!($($arg)*);
        #[cfg(not(feature = "defmt"))]
        { let _ = ($( & $arg ),*); }
    }};
}

macro_rules! debug {
    ($($arg:tt)*) => {{
        #[cfg(feature = "defmt")]
        ::defmt::debug!($($arg)*);
        #[cfg(not(feature = "defmt"))]
        { let _ = ($( & $arg ),*); }
    }};
}

#[allow(unused_imports)]
pub(crate) use {debug, trace};
