//! Stable numeric codes: [`stable_codes!`] writes an enum's code table once.
//!
//! Codes that leave the controller (over the link, in a PIL record, through the C ABI, in a
//! log) must never change meaning. Each such enum is declared through the macro, in the style
//! of smoltcp's `enum_with_unknown!`: one list of `Variant = code` gives the `repr(u8)` enum,
//! [`code`](crate::error::Field::code) (variant → code), `from_code` (code → variant) and `ALL`
//! (every variant, for the tests that check the table both ways). An unknown code decodes to
//! `None` rather than to an `Unknown(u8)` variant: these enums are also the typed values the
//! controller itself produces (a [`crate::Field`] inside a `ConfigError`, a `FaultCode` in a
//! fault), which must not be able to hold a code no variant has.

/// Declare a fieldless `repr(u8)` enum from one `Variant = code` list and generate both
/// directions of its code table: `code(self) -> u8`, `from_code(u8) -> Option<Self>` (`None`:
/// unknown code) and `ALL: &[Self]` in declaration order. Attributes and doc comments on the
/// enum and on each variant pass through.
macro_rules! stable_codes {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident {
            $( $(#[$variant_meta:meta])* $variant:ident = $code:expr, )+
        }
    ) => {
        $(#[$meta])*
        #[repr(u8)]
        $vis enum $name {
            $( $(#[$variant_meta])* $variant = $code, )+
        }

        impl $name {
            /// Every variant, in the order of the code table.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];

            /// This variant's stable code.
            pub const fn code(self) -> u8 {
                self as u8
            }

            /// The variant with this stable code; `None` for a code the table does not have.
            pub const fn from_code(code: u8) -> Option<$name> {
                $(
                    if code == $name::$variant as u8 {
                        return Some($name::$variant);
                    }
                )+
                None
            }
        }
    };
}

pub(crate) use stable_codes;
