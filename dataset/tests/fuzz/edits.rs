//! Edits of a file's bytes and of its JSON, as proptest strategies: what the fuzz harnesses
//! apply to valid manifests and shards.

use proptest::collection::vec;
use proptest::prelude::*;
use proptest::sample::Index;
use serde_json::{Value, json};

use dataset::manifest::FORMAT;

/// An edit of a file's bytes.
#[derive(Debug, Clone)]
pub(crate) enum ByteEdit {
    Flip(Index, u8),
    Set(Index, u8),
    Truncate(Index),
    Insert(Index, Vec<u8>),
    Remove(Index, usize),
}

pub(crate) fn byte_edit() -> impl Strategy<Value = ByteEdit> {
    prop_oneof![
        (any::<Index>(), 0u8..8).prop_map(|(i, b)| ByteEdit::Flip(i, b)),
        (any::<Index>(), json_byte()).prop_map(|(i, b)| ByteEdit::Set(i, b)),
        any::<Index>().prop_map(ByteEdit::Truncate),
        (any::<Index>(), vec(json_byte(), 1..8)).prop_map(|(i, b)| ByteEdit::Insert(i, b)),
        (any::<Index>(), 1usize..32).prop_map(|(i, n)| ByteEdit::Remove(i, n)),
    ]
}

/// Any byte, or one that means something to JSON.
pub(crate) fn json_byte() -> impl Strategy<Value = u8> {
    prop_oneof![
        any::<u8>(),
        proptest::sample::select(b"{}[]\",:0123456789-.eE \\ntfu".to_vec()),
    ]
}

pub(crate) fn apply_bytes(bytes: &mut Vec<u8>, e: &ByteEdit) {
    if bytes.is_empty() {
        if let ByteEdit::Insert(_, b) = e {
            bytes.extend(b);
        }
        return;
    }
    match e {
        ByteEdit::Flip(i, b) => {
            let k = i.index(bytes.len());
            bytes[k] ^= 1 << b;
        }
        ByteEdit::Set(i, b) => {
            let k = i.index(bytes.len());
            bytes[k] = *b;
        }
        ByteEdit::Truncate(i) => bytes.truncate(i.index(bytes.len())),
        ByteEdit::Insert(i, b) => {
            let k = i.index(bytes.len() + 1);
            bytes.splice(k..k, b.iter().copied());
        }
        ByteEdit::Remove(i, n) => {
            let k = i.index(bytes.len());
            bytes.drain(k..(k + n).min(bytes.len()));
        }
    }
}

/// A step into a JSON value.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Seg {
    Key(String),
    At(usize),
}

/// The paths of every node of `v`, the root (empty) first.
pub(crate) fn paths(v: &Value) -> Vec<Vec<Seg>> {
    fn walk(v: &Value, at: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>) {
        out.push(at.clone());
        match v {
            Value::Object(m) => {
                for (k, x) in m {
                    at.push(Seg::Key(k.clone()));
                    walk(x, at, out);
                    at.pop();
                }
            }
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    at.push(Seg::At(i));
                    walk(x, at, out);
                    at.pop();
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(v, &mut Vec::new(), &mut out);
    out
}

pub(crate) fn node<'v>(v: &'v mut Value, path: &[Seg]) -> &'v mut Value {
    path.iter().fold(v, |v, s| match s {
        Seg::Key(k) => &mut v[k.as_str()],
        Seg::At(i) => &mut v[*i],
    })
}

pub(crate) fn node_ref<'v>(v: &'v Value, path: &[Seg]) -> &'v Value {
    path.iter().fold(v, |v, s| match s {
        Seg::Key(k) => &v[k.as_str()],
        Seg::At(i) => &v[*i],
    })
}

/// How a number changes.
#[derive(Debug, Clone)]
pub(crate) enum NumberEdit {
    Negate,
    Add(i64),
    Fraction,
    Set(f64),
}

/// An edit of a JSON document's structure.
#[derive(Debug, Clone)]
pub(crate) enum JsonEdit {
    /// A field or an array element removed.
    Delete(Index),
    /// Any node (the root included) replaced by another value, of any type.
    Replace(Index, Value),
    /// A field's key changed.
    Rename(Index, String),
    /// An array element inserted again after itself.
    Duplicate(Index),
    /// A number changed.
    Number(Index, NumberEdit),
    /// A field added to an object.
    Add(Index, String, Value),
}

/// Words the formats use, so that an edit can make another valid-looking document.
pub(crate) const WORDS: &[&str] = &[
    "",
    "x",
    "D_DE",
    "D_EF",
    "D_FD",
    "DE",
    "ED",
    "EF",
    "FE",
    "FD",
    "DF",
    "daimon",
    "eflesh",
    "flexitac",
    "train",
    "val",
    "../x",
    "/x",
    FORMAT,
    "tactx-paired-dataset/0",
    "F64",
    "F32",
    "F16",
    "BF16",
    "U8",
    "I8",
    "I64",
    "BOOL",
    "F8_E4M3",
    "time",
    "opening",
    "grasp_force",
    "normal_force",
    "indentor_pose",
    "pad_poses",
    "contact",
    "left.eflesh.field",
    "right.eflesh.field",
    "left.daimon.image",
    "left.daimon.scale",
    "right.flexitac.raw",
    "__metadata__",
    "config_sha256",
    "dtype",
    "shape",
    "data_offsets",
    "trajectories",
    "eflesh_magnetometers",
];

pub(crate) fn word() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => proptest::sample::select(WORDS).prop_map(String::from),
        1 => "[ -~]{0,12}",
        // Not ASCII: a message that cuts a value to its first bytes must cut at a character.
        1 => "[a-f0-9\u{e9}\u{3bb}\u{1f600}]{0,16}",
    ]
}

pub(crate) fn json_value() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::from),
        any::<i64>().prop_map(Value::from),
        any::<u64>().prop_map(Value::from),
        // A non-finite float becomes null.
        any::<f64>().prop_map(Value::from),
        (-3i64..300).prop_map(Value::from),
        word().prop_map(Value::from),
        Just(json!([])),
        Just(json!({})),
        Just(json!([0.0, 0.0])),
        Just(json!([0.008, -0.008])),
        Just(json!([1, 2, 3])),
        Just(json!({"a": 1})),
    ]
}

pub(crate) fn json_edit() -> impl Strategy<Value = JsonEdit> {
    let number = prop_oneof![
        Just(NumberEdit::Negate),
        (-3i64..4).prop_map(NumberEdit::Add),
        Just(NumberEdit::Fraction),
        any::<f64>().prop_map(NumberEdit::Set),
    ];
    prop_oneof![
        any::<Index>().prop_map(JsonEdit::Delete),
        (any::<Index>(), json_value()).prop_map(|(i, v)| JsonEdit::Replace(i, v)),
        (any::<Index>(), word()).prop_map(|(i, w)| JsonEdit::Rename(i, w)),
        any::<Index>().prop_map(JsonEdit::Duplicate),
        (any::<Index>(), number).prop_map(|(i, n)| JsonEdit::Number(i, n)),
        (any::<Index>(), word(), json_value()).prop_map(|(i, k, v)| JsonEdit::Add(i, k, v)),
    ]
}

pub(crate) fn number_edited(v: &Value, e: &NumberEdit) -> Value {
    let f = v.as_f64().unwrap_or(0.0);
    match e {
        NumberEdit::Negate => match (v.as_i64(), v.as_u64()) {
            (Some(i), _) => Value::from(i.wrapping_neg()),
            (None, Some(u)) => Value::from(-(u as f64)),
            _ => Value::from(-f),
        },
        NumberEdit::Add(d) => match (v.as_i64(), v.as_u64()) {
            (Some(i), _) => Value::from(i.saturating_add(*d)),
            (None, Some(u)) => Value::from(u.wrapping_add(*d as u64)),
            _ => Value::from(f + *d as f64),
        },
        NumberEdit::Fraction => Value::from(f + 0.5),
        NumberEdit::Set(x) => Value::from(*x),
    }
}

/// Applies `e` to `v`; an edit with nothing to act on (no array for a duplication) does
/// nothing.
pub(crate) fn apply_json(v: &mut Value, e: &JsonEdit) {
    let all = paths(v);
    let pick = |i: &Index, keep: &dyn Fn(&[Seg]) -> bool| -> Option<Vec<Seg>> {
        let c: Vec<&Vec<Seg>> = all.iter().filter(|p| keep(p.as_slice())).collect();
        (!c.is_empty()).then(|| c[i.index(c.len())].clone())
    };
    match e {
        JsonEdit::Delete(i) => {
            if let Some(p) = pick(i, &|p| !p.is_empty()) {
                let (last, parent) = p.split_last().unwrap();
                match (node(v, parent), last) {
                    (Value::Object(m), Seg::Key(k)) => {
                        m.remove(k);
                    }
                    (Value::Array(a), Seg::At(k)) => {
                        a.remove(*k);
                    }
                    _ => unreachable!("a path's parent holds it"),
                }
            }
        }
        JsonEdit::Replace(i, x) => {
            if let Some(p) = pick(i, &|_| true) {
                *node(v, &p) = x.clone();
            }
        }
        JsonEdit::Rename(i, w) => {
            if let Some(p) = pick(i, &|p| matches!(p.last(), Some(Seg::Key(_)))) {
                let (Seg::Key(k), parent) = p.split_last().unwrap() else {
                    unreachable!()
                };
                let m = node(v, parent).as_object_mut().unwrap();
                let x = m.remove(k).unwrap();
                m.insert(w.clone(), x);
            }
        }
        JsonEdit::Duplicate(i) => {
            if let Some(p) = pick(i, &|p| matches!(p.last(), Some(Seg::At(_)))) {
                let (Seg::At(k), parent) = p.split_last().unwrap() else {
                    unreachable!()
                };
                let a = node(v, parent).as_array_mut().unwrap();
                a.insert(*k + 1, a[*k].clone());
            }
        }
        JsonEdit::Number(i, n) => {
            let numbers = |p: &[Seg]| node_ref(v, p).is_number();
            if let Some(p) = pick(i, &numbers) {
                let x = number_edited(node_ref(v, &p), n);
                *node(v, &p) = x;
            }
        }
        JsonEdit::Add(i, k, x) => {
            let objects = |p: &[Seg]| node_ref(v, p).is_object();
            if let Some(p) = pick(i, &objects) {
                node(v, &p)
                    .as_object_mut()
                    .unwrap()
                    .insert(k.clone(), x.clone());
            }
        }
    }
}
