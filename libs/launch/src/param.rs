//! Parameter types and values, and their two spellings: the text of a `-p key:=value` / `--set` value and a YAML
//! value of a launch file.

use std::fmt;

/// The type of a node parameter (the ROS 2 parameter types the nodes use).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamType {
    Bool,
    Int,
    Double,
    String,
    StringList,
}

impl fmt::Display for ParamType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ParamType::Bool => "a bool (true or false)",
            ParamType::Int => "an integer",
            ParamType::Double => "a number",
            ParamType::String => "a string",
            ParamType::StringList => "a list of strings ([a, b])",
        })
    }
}

/// A typed parameter value.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    Bool(bool),
    Int(i64),
    Double(f64),
    Str(String),
    StrList(Vec<String>),
}

impl ParamValue {
    pub fn param_type(&self) -> ParamType {
        match self {
            ParamValue::Bool(_) => ParamType::Bool,
            ParamValue::Int(_) => ParamType::Int,
            ParamValue::Double(_) => ParamType::Double,
            ParamValue::Str(_) => ParamType::String,
            ParamValue::StrList(_) => ParamType::StringList,
        }
    }

    /// The value as the text after `:=` on a node command line; [`ParamType::parse_text`] reads it back exactly.
    pub fn to_text(&self) -> String {
        match self {
            ParamValue::Bool(b) => b.to_string(),
            ParamValue::Int(i) => i.to_string(),
            // `{:?}` is the shortest text that parses back to the same f64 and always marks a double ("60.0").
            ParamValue::Double(x) => format!("{x:?}"),
            ParamValue::Str(s) => quote_string_if_needed(s),
            ParamValue::StrList(items) => {
                let items: Vec<String> = items.iter().map(|s| list_item_text(s)).collect();
                format!("[{}]", items.join(", "))
            }
        }
    }
}

impl ParamType {
    /// Reads a value from its command-line / `--set` text. The error describes what was found instead.
    pub fn parse_text(self, text: &str) -> Result<ParamValue, String> {
        let wrong = || format!("`{text}`");
        match self {
            ParamType::Bool => match text {
                "true" | "True" | "TRUE" => Ok(ParamValue::Bool(true)),
                "false" | "False" | "FALSE" => Ok(ParamValue::Bool(false)),
                _ => Err(wrong()),
            },
            ParamType::Int => text.trim().parse::<i64>().map(ParamValue::Int).map_err(|_| wrong()),
            ParamType::Double => match text.trim().parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(ParamValue::Double(x)),
                _ => Err(wrong()),
            },
            ParamType::String => Ok(ParamValue::Str(unquote(text).to_string())),
            ParamType::StringList => parse_flow_list(text).map(ParamValue::StrList).ok_or_else(wrong),
        }
    }

    /// Reads a value from a launch file's YAML. Integers are accepted for doubles; nothing else is converted.
    /// The error describes what was found instead.
    pub fn from_yaml(self, value: &serde_yaml::Value) -> Result<ParamValue, String> {
        use serde_yaml::Value;
        let wrong = || describe_yaml(value);
        match (self, value) {
            (ParamType::Bool, Value::Bool(b)) => Ok(ParamValue::Bool(*b)),
            (ParamType::Int, Value::Number(n)) => n.as_i64().map(ParamValue::Int).ok_or_else(wrong),
            (ParamType::Double, Value::Number(n)) => match n.as_f64() {
                Some(x) if x.is_finite() => Ok(ParamValue::Double(x)),
                _ => Err(wrong()),
            },
            (ParamType::String, Value::String(s)) => Ok(ParamValue::Str(s.clone())),
            (ParamType::StringList, Value::Sequence(items)) => items
                .iter()
                .map(|item| match item {
                    Value::String(s) => Ok(s.clone()),
                    _ => Err(wrong()),
                })
                .collect::<Result<Vec<_>, _>>()
                .map(ParamValue::StrList),
            _ => Err(wrong()),
        }
    }
}

/// A short description of a YAML value for error messages.
fn describe_yaml(value: &serde_yaml::Value) -> String {
    use serde_yaml::Value;
    match value {
        Value::Null => "nothing (null)".to_string(),
        Value::Bool(b) => format!("the bool {b}"),
        Value::Number(n) => format!("the number {n}"),
        Value::String(s) => format!("the string {s:?}"),
        Value::Sequence(_) => "a list".to_string(),
        Value::Mapping(_) => "a mapping".to_string(),
        Value::Tagged(t) => format!("a value tagged {}", t.tag),
    }
}

/// Strips one pair of matching surrounding quotes (ROS 2 style `-p name:="'text'"`).
fn unquote(text: &str) -> &str {
    for q in ['\'', '"'] {
        if text.len() >= 2 && text.starts_with(q) && text.ends_with(q) {
            return &text[1..text.len() - 1];
        }
    }
    text
}

/// Plain text unless it would be unquoted on reading; then one more pair of single quotes.
fn quote_string_if_needed(s: &str) -> String {
    if unquote(s).len() != s.len() || s.starts_with(['\'', '"']) {
        format!("'{s}'")
    } else {
        s.to_string()
    }
}

/// An element of a flow list: bare when YAML reads it back as the same string, else double-quoted.
fn list_item_text(s: &str) -> String {
    let safe_start = s.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '/' || c == '_');
    let safe_chars = s.chars().all(|c| c.is_ascii_alphanumeric() || "_./-".contains(c));
    let reserved =
        ["true", "false", "null", "yes", "no", "on", "off", "y", "n"].contains(&s.to_ascii_lowercase().as_str());
    if safe_start && safe_chars && !reserved {
        return s.to_string();
    }
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            c if c.is_control() => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A YAML flow list of strings, `[a, "b c"]`; `None` when the text is not one or an element is not a string.
fn parse_flow_list(text: &str) -> Option<Vec<String>> {
    let trimmed = text.trim();
    if !(trimmed.starts_with('[') && trimmed.ends_with(']')) {
        return None;
    }
    let value: serde_yaml::Value = serde_yaml::from_str(trimmed).ok()?;
    match ParamType::StringList.from_yaml(&value) {
        Ok(ParamValue::StrList(items)) => Some(items),
        _ => None,
    }
}
