//! File formats: bytes or text in, core values out, and back. Serialization lives here, not in the types.

/// Declares one serialized shape as two structs from one field list: the files' (snake_case member
/// names) and its camelCase twin for JavaScript (the wasm boundary), so the two cannot drift apart.
/// Type parameters stand for nested shapes that differ between the twins. Each converts into the
/// other.
macro_rules! twin_structs {
    (
        $(#[$meta:meta])*
        $snake:ident / $camel:ident $(<$($param:ident),+>)? {
            $($(#[$field_meta:meta])* pub $field:ident: $type:ty,)*
        }
    ) => {
        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
        $(#[$meta])*
        #[serde(deny_unknown_fields)]
        pub struct $snake $(<$($param),+>)? {
            $($(#[$field_meta])* pub $field: $type,)*
        }

        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
        $(#[$meta])*
        ///
        /// The camelCase twin of the file's struct, for JavaScript.
        #[serde(rename_all = "camelCase", deny_unknown_fields)]
        pub struct $camel $(<$($param),+>)? {
            $($(#[$field_meta])* pub $field: $type,)*
        }

        impl $(<$($param),+>)? From<$snake $(<$($param),+>)?> for $camel $(<$($param),+>)? {
            fn from(value: $snake $(<$($param),+>)?) -> Self {
                $camel { $($field: value.$field,)* }
            }
        }

        impl $(<$($param),+>)? From<$camel $(<$($param),+>)?> for $snake $(<$($param),+>)? {
            fn from(value: $camel $(<$($param),+>)?) -> Self {
                $snake { $($field: value.$field,)* }
            }
        }
    };
}

pub mod calibration_json;
pub mod history_json;
pub mod imucal_json;
pub mod noise_json;
pub mod permalink;
pub mod plan_toml;
pub mod plateau_csv;
pub mod sniff;
pub mod tolerance_toml;
#[cfg(any(feature = "simulate", test))]
pub mod truth_json;
