//! The standard ROS 2 interfaces we use (builtin_interfaces, std_msgs, geometry_msgs),
//! declared like ours so the same checks and CDR apply.

use crate::ros_message;

ros_message! {
    /// builtin_interfaces/Time: seconds and nanoseconds since the epoch.
    Time = "builtin_interfaces" / "Time" {
        sec: i32,
        nanosec: u32,
    }
}

ros_message! {
    /// std_msgs/Header.
    Header = "std_msgs" / "Header" {
        stamp: Time,
        frame_id: String,
    }
}

ros_message! {
    /// geometry_msgs/Point.
    Point = "geometry_msgs" / "Point" {
        x: f64,
        y: f64,
        z: f64,
    }
}

ros_message! {
    /// geometry_msgs/Vector3.
    Vector3 = "geometry_msgs" / "Vector3" {
        x: f64,
        y: f64,
        z: f64,
    }
}

impl Time {
    /// The time `nanos` nanoseconds after the epoch (saturating at the i32 seconds range).
    pub fn from_nanos(nanos: u64) -> Self {
        let sec = (nanos / 1_000_000_000).min(i32::MAX as u64) as i32;
        Time { sec, nanosec: (nanos % 1_000_000_000) as u32 }
    }

    /// Nanoseconds since the epoch (0 for times before it).
    pub fn as_nanos(&self) -> u64 {
        (self.sec.max(0) as u64) * 1_000_000_000 + self.nanosec as u64
    }
}
