//! The grid of a sweep: its Cartesian product, the run ids, and setting dotted case keys
//! (`"capsule.capillary_number"`) into the nested tables of a case.

use toml::{Table, Value};

/// One dotted case key and the values it takes, in the order they are listed.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub key: String,
    pub values: Vec<Value>,
}

/// Flatten a table into `(dotted key, leaf value)` pairs, sorted by key. `[grid]` may be
/// written with quoted dotted keys (`"capsule.radius_ratio" = [...]`) or as nested tables
/// (`capsule.radius_ratio = [...]`, `[grid.capsule]`): both give the same leaves.
pub fn flatten(table: &Table) -> Vec<(String, Value)> {
    fn walk(prefix: &str, table: &Table, out: &mut Vec<(String, Value)>) {
        for (key, value) in table {
            let dotted = if prefix.is_empty() {
                key.clone()
            } else {
                format!("{prefix}.{key}")
            };
            match value {
                Value::Table(inner) => walk(&dotted, inner, out),
                leaf => out.push((dotted, leaf.clone())),
            }
        }
    }
    let mut out = Vec::new();
    walk("", table, &mut out);
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

/// The Cartesian product of the axes, the last axis varying fastest. Each combination lists
/// the value index along each axis. No axes: one combination (the base case with `[set]`).
pub fn cartesian_product(axes: &[Axis]) -> Vec<Vec<usize>> {
    let mut combinations = vec![Vec::new()];
    for axis in axes {
        let mut next = Vec::with_capacity(combinations.len() * axis.values.len());
        for combination in &combinations {
            for index in 0..axis.values.len() {
                let mut c = combination.clone();
                c.push(index);
                next.push(c);
            }
        }
        combinations = next;
    }
    combinations
}

/// The labels naming the axes in run ids: the last segment of each dotted key
/// (`capillary_number`), or the whole dotted key for the axes whose last segments clash.
pub fn axis_labels(axes: &[Axis]) -> Vec<String> {
    let last = |key: &str| key.rsplit('.').next().unwrap_or(key).to_string();
    axes.iter()
        .map(|axis| {
            let label = last(&axis.key);
            let clashes = axes
                .iter()
                .filter(|other| last(&other.key) == label)
                .count();
            if clashes > 1 {
                axis.key.clone()
            } else {
                label
            }
        })
        .collect()
}

/// The run id of one combination: `label=value` pairs joined by `__`, e.g.
/// `capillary_number=0.02__radius_ratio=1.63`. Only `[A-Za-z0-9._=+-]` survive; anything
/// else becomes `_`, so the id is a safe directory name on every file system.
pub fn run_id(labels: &[String], values: &[&Value]) -> String {
    if labels.is_empty() {
        return "base".to_string();
    }
    labels
        .iter()
        .zip(values)
        .map(|(label, value)| format!("{}={}", sanitise(label), sanitise(&value_label(value))))
        .collect::<Vec<_>>()
        .join("__")
}

/// A value as it appears in a run id and in `sweep.csv`: numbers in the shortest form that
/// reads back to the same value (`0.02`, `1e-5`), strings without quotes.
pub fn value_label(value: &Value) -> String {
    match value {
        Value::Float(f) => float_label(*f),
        Value::Integer(i) => i.to_string(),
        Value::String(s) => s.clone(),
        Value::Boolean(b) => b.to_string(),
        other => other.to_string(),
    }
}

/// The shorter of Rust's plain (`0.00001`) and exponent (`1e-5`) forms; both round-trip.
fn float_label(f: f64) -> String {
    let plain = format!("{f}");
    let exponent = format!("{f:e}");
    if exponent.len() < plain.len() {
        exponent
    } else {
        plain
    }
}

fn sanitise(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._=+-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Where a dotted key cannot be set: the prefix that is not a table and what it is, or the
/// index past an array of tables (`kind` "index", `tables` its length).
#[derive(Debug, PartialEq)]
pub struct NotATable {
    pub blocking: String,
    pub kind: &'static str,
    pub tables: usize,
}

impl std::fmt::Display for NotATable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.kind == "index" {
            write!(
                f,
                "`{}`: the array has {} table{} (indices 1 to {}), and the index must be \
                 followed by a key",
                self.blocking,
                self.tables,
                if self.tables == 1 { "" } else { "s" },
                self.tables
            )
        } else {
            write!(f, "`{}` is a {}, not a table", self.blocking, self.kind)
        }
    }
}

/// Set `value` at the dotted `key` of `case`, creating the tables on the way that the case
/// does not have yet (`capsule.centre_x` in a case without `[capsule]`). Whether the key
/// exists in the case schema is decided afterwards by validating the whole case.
///
/// An array of tables (`[[capsule]]`) is addressed by a 1-based index, as `capsule check`
/// numbers the capsules and the outputs' `c1_…` columns do: `capsule.2.radius_ratio` sets the
/// second capsule's (also written `capsule[2].radius_ratio`, as the case's messages name it);
/// `capsule.radius_ratio` sets it in every capsule of the array.
pub fn set_dotted(case: &mut Table, key: &str, value: Value) -> Result<(), NotATable> {
    let key = key.replace('[', ".").replace(']', "");
    let segments: Vec<&str> = key.split('.').collect();
    set_in_table(case, &segments, 0, &value)
}

fn set_in_table(
    table: &mut Table,
    segments: &[&str],
    depth: usize,
    value: &Value,
) -> Result<(), NotATable> {
    let segment = segments[depth];
    if depth + 1 == segments.len() {
        table.insert(segment.to_string(), value.clone());
        return Ok(());
    }
    let entry = table
        .entry(segment.to_string())
        .or_insert_with(|| Value::Table(Table::new()));
    set_in_value(entry, segments, depth + 1, value)
}

/// Continue at `segments[depth]` inside `entry`, the value of `segments[..depth]`.
fn set_in_value(
    entry: &mut Value,
    segments: &[&str],
    depth: usize,
    value: &Value,
) -> Result<(), NotATable> {
    let blocked = |kind| NotATable {
        blocking: segments[..depth].join("."),
        kind,
        tables: 0,
    };
    match entry {
        // A single table is the array of one: `capsule.1.points` of a `[capsule]` case.
        Value::Table(inner) => match segments[depth].parse::<usize>() {
            Ok(1) if depth + 1 < segments.len() => set_in_table(inner, segments, depth + 1, value),
            Ok(_) => Err(NotATable {
                blocking: segments[..=depth].join("."),
                kind: "index",
                tables: 1,
            }),
            Err(_) => set_in_table(inner, segments, depth, value),
        },
        Value::Array(items) if items.iter().all(Value::is_table) => {
            match segments[depth].parse::<usize>() {
                Ok(k) if (1..=items.len()).contains(&k) && depth + 1 < segments.len() => {
                    set_in_value(&mut items[k - 1], segments, depth + 1, value)
                }
                Ok(_) => Err(NotATable {
                    blocking: segments[..=depth].join("."),
                    kind: "index",
                    tables: items.len(),
                }),
                Err(_) => items
                    .iter_mut()
                    .try_for_each(|item| set_in_value(item, segments, depth, value)),
            }
        }
        other => Err(blocked(other.type_str())),
    }
}
