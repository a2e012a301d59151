//! [`ros_message!`]: one declaration gives the Rust struct and its ROS 2 interface.

/// Declares a message struct (public fields in `.msg` order, serde in that order, which is
/// what CDR needs) and its [`RosType`](crate::RosType) / [`RosMessage`](crate::RosMessage)
/// impls. `[const …;]` items (in brackets, before the fields) become associated constants and the type's `.msg` constants.
/// `Vec<u8>` fields must carry `#[serde(with = "serde_bytes")]` (one copy, not per byte).
#[macro_export]
macro_rules! ros_message {
    (
        $(#[$meta:meta])*
        $name:ident = $package:literal / $type:literal { $($body:tt)* }
    ) => {
        $crate::ros_message!(@ $(#[$meta])* $name, $package, "msg", $type, { $($body)* });
    };
    (
        $(#[$meta:meta])*
        $name:ident = $package:literal / action $type:literal { $($body:tt)* }
    ) => {
        $crate::ros_message!(@ $(#[$meta])* $name, $package, "action", $type, { $($body)* });
    };
    (@ $(#[$meta:meta])* $name:ident, $package:literal, $kind:literal, $type:literal, {
            $([$(const $cname:ident : $cty:ty = $cval:expr;)*])?
            $($(#[$fmeta:meta])* $field:ident : $fty:ty),* $(,)?
    }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
        pub struct $name {
            $($(#[$fmeta])* pub $field: $fty,)*
        }

        impl $name {
            $($(pub const $cname: $cty = $cval;)*)?
        }

        impl $crate::RosType for $name {
            fn ros_type() -> String {
                concat!($package, "/", $type).to_string()
            }
        }

        impl $crate::RosMessage for $name {
            const TYPE_NAME: &'static str = concat!($package, "/", $kind, "/", $type);

            fn fields() -> Vec<(&'static str, String)> {
                // `r#type` is the ROS field `type`.
                vec![$((stringify!($field).trim_start_matches("r#"), <$fty as $crate::RosType>::ros_type())),*]
            }

            fn constants() -> Vec<(&'static str, String, String)> {
                vec![$($((stringify!($cname), <$cty as $crate::RosType>::ros_type(), Self::$cname.to_string())),*)?]
            }
        }

        #[cfg(feature = "ros2")]
        impl ros2_client::Message for $name {}
    };
}

/// Implements [`CaseMessage`](crate::CaseMessage) for types whose field `header` is a
/// [`CaseHeader`](crate::CaseHeader).
macro_rules! case_message {
    ($($name:ident),* $(,)?) => {
        $(impl $crate::CaseMessage for $name {
            fn case_header(&self) -> &$crate::CaseHeader {
                &self.header
            }
            fn case_header_mut(&mut self) -> &mut $crate::CaseHeader {
                &mut self.header
            }
        })*
    };
}
pub(crate) use case_message;

/// Implements [`CaseMessage`](crate::CaseMessage) for step results: a `header` and an `outcome`.
macro_rules! step_message {
    ($($name:ident),* $(,)?) => {
        $(impl $crate::CaseMessage for $name {
            fn case_header(&self) -> &$crate::CaseHeader {
                &self.header
            }
            fn case_header_mut(&mut self) -> &mut $crate::CaseHeader {
                &mut self.header
            }
            fn outcome_mut(&mut self) -> Option<&mut $crate::StepOutcome> {
                Some(&mut self.outcome)
            }
        })*
    };
}
pub(crate) use step_message;
