//! The standard ROS 2 interfaces of a Foxglove / RViz strain map: `visualization_msgs/Marker`
//! and the types it is made of, as in ROS 2 Jazzy (texts in `ros_std/`, checked field for
//! field like ours). Not `valvetrack_msgs` types: no case header, no content hash.

use crate::{ros_message, Header, Point, Vector3};

ros_message! {
    /// builtin_interfaces/Duration.
    Duration = "builtin_interfaces" / "Duration" {
        sec: i32,
        nanosec: u32,
    }
}

ros_message! {
    /// std_msgs/ColorRGBA: components in [0, 1].
    ColorRGBA = "std_msgs" / "ColorRGBA" {
        r: f32,
        g: f32,
        b: f32,
        a: f32,
    }
}

ros_message! {
    /// geometry_msgs/Quaternion (the .msg default is the identity, w = 1; Rust's `Default` is
    /// all zeros: use [`Quaternion::IDENTITY`]).
    Quaternion = "geometry_msgs" / "Quaternion" {
        x: f64,
        y: f64,
        z: f64,
        w: f64,
    }
}

ros_message! {
    /// geometry_msgs/Pose.
    Pose = "geometry_msgs" / "Pose" {
        position: Point,
        orientation: Quaternion,
    }
}

ros_message! {
    /// sensor_msgs/CompressedImage.
    CompressedImage = "sensor_msgs" / "CompressedImage" {
        header: Header,
        format: String,
        #[serde(with = "serde_bytes")]
        data: Vec<u8>,
    }
}

ros_message! {
    /// visualization_msgs/UVCoordinate.
    UVCoordinate = "visualization_msgs" / "UVCoordinate" {
        u: f32,
        v: f32,
    }
}

ros_message! {
    /// visualization_msgs/MeshFile.
    MeshFile = "visualization_msgs" / "MeshFile" {
        filename: String,
        #[serde(with = "serde_bytes")]
        data: Vec<u8>,
    }
}

ros_message! {
    /// visualization_msgs/Marker: a shape RViz and Foxglove draw (ours: a TRIANGLE_LIST with a
    /// colour per corner).
    Marker = "visualization_msgs" / "Marker" {
        [
            const ARROW: i32 = 0;
            const CUBE: i32 = 1;
            const SPHERE: i32 = 2;
            const CYLINDER: i32 = 3;
            const LINE_STRIP: i32 = 4;
            const LINE_LIST: i32 = 5;
            const CUBE_LIST: i32 = 6;
            const SPHERE_LIST: i32 = 7;
            const POINTS: i32 = 8;
            const TEXT_VIEW_FACING: i32 = 9;
            const MESH_RESOURCE: i32 = 10;
            const TRIANGLE_LIST: i32 = 11;
            const ARROW_STRIP: i32 = 12;
            const ADD: i32 = 0;
            const MODIFY: i32 = 0;
            const DELETE: i32 = 2;
            const DELETEALL: i32 = 3;
        ]
        header: Header,
        ns: String,
        id: i32,
        r#type: i32,
        action: i32,
        pose: Pose,
        scale: Vector3,
        color: ColorRGBA,
        lifetime: Duration,
        frame_locked: bool,
        points: Vec<Point>,
        colors: Vec<ColorRGBA>,
        texture_resource: String,
        texture: CompressedImage,
        uv_coordinates: Vec<UVCoordinate>,
        text: String,
        mesh_resource: String,
        mesh_file: MeshFile,
        mesh_use_embedded_materials: bool,
    }
}

impl Quaternion {
    /// No rotation.
    pub const IDENTITY: Quaternion = Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 };
}
