//! Structs whose fields of one type are also a list by name.
//!
//! [`named_fields!`] declares a struct and, for a group of its fields of one
//! type, the list of their names and accessors that give them in that order,
//! so that a writer, a reader or a check loops over the one list instead of
//! naming the fields again (the summary quantities of a run, the statistics
//! of a Monte Carlo series, the numbers of a distribution).

/// Declares a struct with `pub` fields and a named group of fields of one
/// type, and for the group, on the struct:
/// - `pub const NAMES: [&str; N]`, the field names in declaration order,
/// - `fn list(&self) -> [(&str, &T); N]` and
///   `fn list_mut(&mut self) -> [(&str, &mut T); N]`, the fields in that order.
///
/// ```text
/// named_fields! {
///     /// Doc of the struct.
///     #[derive(Debug)]
///     pub struct S {
///         /// Other fields, written out.
///         pub name: String,
///     }
///     /// Doc of the list and its accessors.
///     values, values_mut, VALUES: Vec<f64> {
///         /// Doc of the field.
///         a,
///         /// Doc of the field.
///         b,
///     }
/// }
/// ```
///
/// The other fields come first in the struct, then the group.
macro_rules! named_fields {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $( $(#[$fmeta:meta])* pub $field:ident : $fty:ty, )*
        }
        $(#[$lmeta:meta])*
        $list:ident, $list_mut:ident, $names:ident: $ty:ty {
            $( $(#[$nmeta:meta])* $named:ident, )*
        }
    ) => {
        $(#[$meta])*
        pub struct $name {
            $( $(#[$fmeta])* pub $field: $fty, )*
            $( $(#[$nmeta])* pub $named: $ty, )*
        }
        impl $name {
            $(#[$lmeta])*
            pub const $names: [&'static str; [$(stringify!($named)),*].len()] =
                [$(stringify!($named)),*];
            $(#[$lmeta])*
            pub fn $list(&self) -> [(&'static str, &$ty); $name::$names.len()] {
                [$( (stringify!($named), &self.$named), )*]
            }
            $(#[$lmeta])*
            pub fn $list_mut(&mut self) -> [(&'static str, &mut $ty); $name::$names.len()] {
                [$( (stringify!($named), &mut self.$named), )*]
            }
        }
    };
}
pub(crate) use named_fields;

#[cfg(test)]
mod tests {
    named_fields! {
        /// A test struct.
        #[derive(Debug, Default)]
        pub struct Probe {
            /// Not in the list.
            pub label: String,
        }
        /// The listed fields.
        values, values_mut, VALUES: u32 {
            /// First.
            first,
            /// Second.
            second,
        }
    }

    #[test]
    fn the_list_reaches_the_fields_it_names_in_declaration_order() {
        let mut p = Probe::default();
        for (k, (_, v)) in p.values_mut().into_iter().enumerate() {
            *v = 10 + k as u32;
        }
        assert_eq!((p.first, p.second), (10, 11));
        assert_eq!(Probe::VALUES, ["first", "second"]);
        let seen: Vec<(&str, u32)> = p.values().into_iter().map(|(k, v)| (k, *v)).collect();
        assert_eq!(seen, [("first", 10), ("second", 11)]);
        assert!(p.label.is_empty());
    }
}
