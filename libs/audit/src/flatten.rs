//! A message's fields as leaves by path, made by a serde serializer (no JSON tree: a
//! numeric array costs 8 bytes per element, byte arrays stay bytes), for the difference
//! report. Paths join field names with `.` and index sequences of messages with `[i]`
//! (`frames[3].mesh.vertices`); a sequence of numbers is one leaf. `header` fields are left
//! out at every depth (stamps and provenance are not content).

use std::collections::BTreeMap;

use serde::ser::{self, Serialize};

/// One field's value.
#[derive(Debug, Clone, PartialEq)]
pub enum Leaf {
    /// Numbers (and a sequence of them), as f64 (exact for every integer type we use).
    Numbers(Vec<f64>),
    /// `uint8[]` fields (volume data, boundary tags).
    Bytes(Vec<u8>),
    /// Text and flags.
    Text(Vec<String>),
}

/// Path → value of every field of `value`.
pub fn flatten<T: Serialize>(value: &T) -> Result<BTreeMap<String, Leaf>, String> {
    let mut f = Flattener { path: String::new(), leaves: BTreeMap::new() };
    value.serialize(&mut f).map_err(|e| e.0)?;
    Ok(f.leaves)
}

#[derive(Debug)]
pub struct Error(String);

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for Error {}
impl ser::Error for Error {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        Error(msg.to_string())
    }
}

struct Flattener {
    path: String,
    leaves: BTreeMap<String, Leaf>,
}

impl Flattener {
    fn number(&mut self, x: f64) {
        match self.leaves.entry(self.path.clone()).or_insert_with(|| Leaf::Numbers(Vec::new())) {
            Leaf::Numbers(v) => v.push(x),
            other => *other = Leaf::Text(vec![format!("{other:?}")]),
        }
    }

    fn text(&mut self, s: String) {
        match self.leaves.entry(self.path.clone()).or_insert_with(|| Leaf::Text(Vec::new())) {
            Leaf::Text(v) => v.push(s),
            other => *other = Leaf::Text(vec![format!("{other:?}")]),
        }
    }

    /// Runs `f` with `component` appended to the path (`.name`, or `[i]` with no dot).
    fn within<R>(&mut self, component: &str, f: impl FnOnce(&mut Self) -> R) -> R {
        let len = self.path.len();
        if !self.path.is_empty() && !component.starts_with('[') {
            self.path.push('.');
        }
        self.path.push_str(component);
        let result = f(self);
        self.path.truncate(len);
        result
    }
}

/// A sequence (or tuple): numbers go into the sequence's own leaf, messages get an index.
struct Sequence<'a> {
    f: &'a mut Flattener,
    index: usize,
}

impl Sequence<'_> {
    fn element<T: ?Sized + Serialize>(&mut self, value: &T) -> Result<(), Error> {
        let index = self.index;
        self.index += 1;
        value.serialize(Element { f: self.f, index })
    }
}

/// One element of a sequence: a number or text is appended where the sequence is; a
/// message descends under `[index]`.
struct Element<'a> {
    f: &'a mut Flattener,
    index: usize,
}

macro_rules! numbers {
    (|$s:ident| $flattener:expr; $($method:ident: $ty:ty),*) => {
        $(fn $method(self, v: $ty) -> Result<(), Error> {
            let $s = self;
            $flattener.number(v as f64);
            Ok(())
        })*
    };
}

macro_rules! unsupported {
    ($($method:ident($($arg:ty),*) -> $ret:ty),*) => {
        $(fn $method(self, $(_: $arg),*) -> Result<$ret, Error> {
            Err(Error(concat!("message fields have no ", stringify!($method)).into()))
        })*
    };
}

macro_rules! leaf_serializer {
    ($target:ty, $struct_ser:ty, |$s:ident| $flattener:expr, $descend:expr) => {
        impl<'a> ser::Serializer for $target {
            type Ok = ();
            type Error = Error;
            type SerializeSeq = Sequence<'a>;
            type SerializeTuple = Sequence<'a>;
            type SerializeTupleStruct = ser::Impossible<(), Error>;
            type SerializeTupleVariant = ser::Impossible<(), Error>;
            type SerializeMap = ser::Impossible<(), Error>;
            type SerializeStruct = $struct_ser;
            type SerializeStructVariant = ser::Impossible<(), Error>;

            numbers!(|$s| $flattener; serialize_i8: i8, serialize_i16: i16, serialize_i32: i32, serialize_i64: i64,
                serialize_u8: u8, serialize_u16: u16, serialize_u32: u32, serialize_u64: u64,
                serialize_f32: f32, serialize_f64: f64);

            fn serialize_bool(self, v: bool) -> Result<(), Error> {
                let $s = self;
                $flattener.text(v.to_string());
                Ok(())
            }
            fn serialize_char(self, v: char) -> Result<(), Error> {
                let $s = self;
                $flattener.text(v.to_string());
                Ok(())
            }
            fn serialize_str(self, v: &str) -> Result<(), Error> {
                let $s = self;
                $flattener.text(v.to_string());
                Ok(())
            }
            fn serialize_bytes(self, v: &[u8]) -> Result<(), Error> {
                let $s = self;
                let f = $flattener;
                f.leaves.insert(f.path.clone(), Leaf::Bytes(v.to_vec()));
                Ok(())
            }
            fn serialize_seq(self, _: Option<usize>) -> Result<Sequence<'a>, Error> {
                let $s = self;
                Ok(Sequence { f: $flattener, index: 0 })
            }
            fn serialize_tuple(self, _: usize) -> Result<Sequence<'a>, Error> {
                let $s = self;
                Ok(Sequence { f: $flattener, index: 0 })
            }
            fn serialize_struct(self, _: &'static str, _: usize) -> Result<$struct_ser, Error> {
                let $s = self;
                Ok($descend)
            }
            fn serialize_some<T: ?Sized + Serialize>(self, value: &T) -> Result<(), Error> {
                value.serialize(self)
            }
            fn serialize_newtype_struct<T: ?Sized + Serialize>(self, _: &'static str, value: &T) -> Result<(), Error> {
                value.serialize(self)
            }
            unsupported!(serialize_none() -> (), serialize_unit() -> (), serialize_unit_struct(&'static str) -> (),
                serialize_unit_variant(&'static str, u32, &'static str) -> (),
                serialize_tuple_struct(&'static str, usize) -> ser::Impossible<(), Error>,
                serialize_tuple_variant(&'static str, u32, &'static str, usize) -> ser::Impossible<(), Error>,
                serialize_map(Option<usize>) -> ser::Impossible<(), Error>,
                serialize_struct_variant(&'static str, u32, &'static str, usize) -> ser::Impossible<(), Error>);
            fn serialize_newtype_variant<T: ?Sized + Serialize>(
                self, _: &'static str, _: u32, _: &'static str, _: &T,
            ) -> Result<(), Error> {
                Err(Error("message fields have no enums".into()))
            }
        }
    };
}

/// The fields of a message at the current path.
struct Fields<'a> {
    f: &'a mut Flattener,
}

/// The fields of a message that is element `index` of a sequence.
struct IndexedFields<'a> {
    f: &'a mut Flattener,
    len: usize,
}

leaf_serializer!(&'a mut Flattener, Fields<'a>, |s| s, Fields { f: s });
leaf_serializer!(Element<'a>, IndexedFields<'a>, |s| s.f, {
    let len = s.f.path.len();
    s.f.path.push_str(&format!("[{}]", s.index));
    IndexedFields { f: s.f, len }
});

fn field<T: ?Sized + Serialize>(f: &mut Flattener, key: &'static str, value: &T) -> Result<(), Error> {
    if key == "header" {
        return Ok(());
    }
    f.within(key, |f| value.serialize(f))
}

impl ser::SerializeStruct for Fields<'_> {
    type Ok = ();
    type Error = Error;
    fn serialize_field<T: ?Sized + Serialize>(&mut self, key: &'static str, value: &T) -> Result<(), Error> {
        field(self.f, key, value)
    }
    fn end(self) -> Result<(), Error> {
        Ok(())
    }
}

impl ser::SerializeStruct for IndexedFields<'_> {
    type Ok = ();
    type Error = Error;
    fn serialize_field<T: ?Sized + Serialize>(&mut self, key: &'static str, value: &T) -> Result<(), Error> {
        field(self.f, key, value)
    }
    fn end(self) -> Result<(), Error> {
        self.f.path.truncate(self.len);
        Ok(())
    }
}

impl ser::SerializeSeq for Sequence<'_> {
    type Ok = ();
    type Error = Error;
    fn serialize_element<T: ?Sized + Serialize>(&mut self, value: &T) -> Result<(), Error> {
        self.element(value)
    }
    fn end(self) -> Result<(), Error> {
        Ok(())
    }
}

impl ser::SerializeTuple for Sequence<'_> {
    type Ok = ();
    type Error = Error;
    fn serialize_element<T: ?Sized + Serialize>(&mut self, value: &T) -> Result<(), Error> {
        self.element(value)
    }
    fn end(self) -> Result<(), Error> {
        Ok(())
    }
}
