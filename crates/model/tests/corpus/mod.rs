//! The hostile-URDF corpus: mutations of `assets/lsms.urdf`, one family per class of nonsense the
//! loader must refuse (with the words its one-line error must contain), and the mutations it must
//! still accept. Shared by the model crate's own test (`CraneModel::from_urdf_str` directly) and the
//! command line's (`lsms geometry --urdf FILE`).
#![allow(dead_code)]

use crate::rng::Rng;
use std::ops::Range;

// ---------------------------------------------------------------------------------------------
// A small scanner of the reference file: its elements and attributes with their byte ranges.
// ---------------------------------------------------------------------------------------------

#[derive(Clone, Debug)]
struct Elem {
    tag: String,
    name: Option<String>,
    /// The whole element, start tag to end tag.
    range: Range<usize>,
    /// The start tag only.
    start: Range<usize>,
    /// Where its content ends (before `</tag>`), or `None` if self-closing.
    inner_end: Option<usize>,
    /// Index of the top-level element (child of `<robot>`) it belongs to, if any.
    top: Option<usize>,
    parent: Option<usize>,
}

#[derive(Clone, Debug)]
struct Attr {
    elem: usize,
    name: String,
    value: Range<usize>,
}

struct Scan {
    elems: Vec<Elem>,
    attrs: Vec<Attr>,
}

fn scan(text: &str) -> Scan {
    let b = text.as_bytes();
    let mut elems: Vec<Elem> = Vec::new();
    let mut attrs = Vec::new();
    let mut stack: Vec<usize> = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        if text[i..].starts_with("<!--") {
            i += text[i..].find("-->").expect("comment ends") + 3;
            continue;
        }
        if text[i..].starts_with("<?") {
            i += text[i..].find("?>").expect("PI ends") + 2;
            continue;
        }
        if text[i..].starts_with("</") {
            let end = i + text[i..].find('>').expect("end tag ends") + 1;
            let k = stack.pop().expect("balanced");
            elems[k].inner_end = Some(i);
            elems[k].range.end = end;
            i = end;
            continue;
        }
        // A start tag.
        let start = i;
        i += 1;
        let name_end = i + text[i..]
            .find(|c: char| c.is_whitespace() || c == '>' || c == '/')
            .unwrap();
        let tag = text[i..name_end].to_string();
        i = name_end;
        let k = elems.len();
        let parent = stack.last().copied();
        let top = match stack.len() {
            0 => None,
            1 => Some(k),
            _ => elems[stack[1]].top,
        };
        elems.push(Elem {
            tag,
            name: None,
            range: start..start,
            start: start..start,
            inner_end: None,
            top,
            parent,
        });
        loop {
            while b[i].is_ascii_whitespace() {
                i += 1;
            }
            if b[i] == b'/' {
                i += 2;
                elems[k].range.end = i;
                elems[k].start.end = i;
                break;
            }
            if b[i] == b'>' {
                i += 1;
                elems[k].start.end = i;
                stack.push(k);
                break;
            }
            let eq = i + text[i..].find('=').unwrap();
            let aname = text[i..eq].trim().to_string();
            let q = eq + 1 + text[eq + 1..].find('"').unwrap();
            let vend = q + 1 + text[q + 1..].find('"').unwrap();
            // An element's name; an <encoder>'s is the joint it reads, a <motor_encoder>'s its
            // motor, a <load_cell>'s its cable.
            let named_by = match elems[k].tag.as_str() {
                "encoder" => "joint",
                "motor_encoder" => "motor",
                "load_cell" => "cable",
                _ => "name",
            };
            if aname == "name" || aname == named_by {
                elems[k].name = Some(text[q + 1..vend].to_string());
            }
            attrs.push(Attr {
                elem: k,
                name: aname,
                value: q + 1..vend,
            });
            i = vend + 1;
        }
    }
    assert!(stack.is_empty(), "the reference file is balanced");
    Scan { elems, attrs }
}

/// Replace `range` of `text` by `with`.
fn splice(text: &str, range: Range<usize>, with: &str) -> String {
    let mut s = String::with_capacity(text.len() + with.len());
    s.push_str(&text[..range.start]);
    s.push_str(with);
    s.push_str(&text[range.end..]);
    s
}

/// The text without attribute `a` (and the blank before it).
fn remove_attr(text: &str, a: &Attr) -> String {
    let name_start = a.value.start - 2 - a.name.len();
    let from = text[..name_start].trim_end().len();
    splice(text, from..a.value.end + 1, "")
}

/// Attributes the URDF format requires: (element, attribute).
const REQUIRED: &[(&str, &str)] = &[
    ("mass", "value"),
    ("inertia", "ixx"),
    ("inertia", "ixy"),
    ("inertia", "ixz"),
    ("inertia", "iyy"),
    ("inertia", "iyz"),
    ("inertia", "izz"),
    ("box", "size"),
    ("cylinder", "radius"),
    ("cylinder", "length"),
    ("sphere", "radius"),
    ("axis", "xyz"),
    ("color", "rgba"),
    ("material", "name"),
    ("parent", "link"),
    ("child", "link"),
];

fn missing_attrs(text: &str, s: &Scan, rng: &mut Rng, out: &mut Vec<Case>) {
    let c = "missing attr";
    let candidates: Vec<&Attr> = s
        .attrs
        .iter()
        .filter(|a| {
            let e = &s.elems[a.elem];
            e.top.is_some_and(|t| t != a.elem)
                && REQUIRED.iter().any(|(t, n)| *t == e.tag && *n == a.name)
        })
        .collect();
    assert!(candidates.len() > 40);
    for _ in 0..30 {
        let a = *rng.pick(&candidates);
        let e = &s.elems[a.elem];
        let owner = owner_needle(s, e);
        out.push(Case {
            class: c,
            label: format!("{owner} <{}> without '{}'", e.tag, a.name),
            text: remove_attr(text, a),
            needles: vec![owner, format!("'{}'", a.name), "missing".into()],
        });
    }
}

/// Number attributes of the URDF proper: (element, attribute, count of numbers).
const URDF_NUMBERS: &[(&str, &str, usize)] = &[
    ("origin", "xyz", 3),
    ("origin", "rpy", 3),
    ("axis", "xyz", 3),
    ("mass", "value", 1),
    ("inertia", "ixx", 1),
    ("inertia", "ixy", 1),
    ("inertia", "ixz", 1),
    ("inertia", "iyy", 1),
    ("inertia", "iyz", 1),
    ("inertia", "izz", 1),
    ("limit", "lower", 1),
    ("limit", "upper", 1),
    ("limit", "effort", 1),
    ("limit", "velocity", 1),
    ("limit", "acceleration", 1),
    ("box", "size", 3),
    ("cylinder", "radius", 1),
    ("cylinder", "length", 1),
    ("sphere", "radius", 1),
    ("color", "rgba", 4),
];

/// Number attributes of the `<lsms>` extension.
const LSMS_NUMBERS: &[&str] = &[
    "gear_ratio",
    "motor_max_speed",
    "motor_max_accel",
    "spool_radius",
    "ea",
    "damping",
    "mass_per_length",
    "noise",
    "quantum",
    "rate",
    "latency",
];

/// A number attribute of the reference file and the words that must name it in an error.
#[derive(Clone, Debug)]
struct NumAttr {
    attr: Attr,
    tag: String,
    count: usize,
    needles: Vec<String>,
    lsms: bool,
}

fn owner_needle(s: &Scan, e: &Elem) -> String {
    let mut at = e;
    // Inside <lsms>: the cable or the waist; elsewhere the link, joint or material.
    loop {
        if at.tag == "cable" {
            return format!("cable name=\"{}\"", at.name.clone().unwrap());
        }
        if at.tag == "waist" {
            return "waist".into();
        }
        for (tag, key) in [
            ("encoder", "joint"),
            ("motor_encoder", "motor"),
            ("load_cell", "cable"),
        ] {
            if at.tag == tag {
                return format!("{tag} {key}=\"{}\"", at.name.clone().unwrap());
            }
        }
        match at.parent {
            Some(p) if s.elems[p].tag != "robot" => at = &s.elems[p],
            _ => break,
        }
    }
    format!("{} '{}'", at.tag, at.name.clone().unwrap())
}

fn number_attrs(s: &Scan) -> Vec<NumAttr> {
    let mut out = Vec::new();
    for a in &s.attrs {
        let e = &s.elems[a.elem];
        let in_lsms = e.top.is_some_and(|t| s.elems[t].tag == "lsms");
        let count = if in_lsms {
            LSMS_NUMBERS.contains(&a.name.as_str()).then_some(1)
        } else {
            URDF_NUMBERS
                .iter()
                .find(|(t, n, _)| *t == e.tag && *n == a.name)
                .map(|x| x.2)
        };
        let Some(count) = count else { continue };
        if e.top.is_none() {
            continue;
        }
        out.push(NumAttr {
            attr: a.clone(),
            tag: e.tag.clone(),
            count,
            needles: vec![owner_needle(s, e), format!("{}", a.name)],
            lsms: in_lsms,
        });
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Cases and their runs.
// ---------------------------------------------------------------------------------------------

/// One mutated file: its class, what was done, the text, and the words its error must contain.
pub struct Case {
    /// Class of the mutation (for the tally).
    pub class: &'static str,
    /// What was done.
    pub label: String,
    /// The mutated URDF.
    pub text: String,
    /// Words the one-line error must contain (all of them).
    pub needles: Vec<String>,
}

// ---------------------------------------------------------------------------------------------
// The families.
// ---------------------------------------------------------------------------------------------

fn elems_with<'a>(s: &'a Scan, tag: &'a str) -> impl Iterator<Item = (usize, &'a Elem)> + 'a {
    s.elems
        .iter()
        .enumerate()
        .filter(move |(_, e)| e.tag == tag)
}

fn top_level<'a>(s: &'a Scan, tag: &'a str) -> Vec<&'a Elem> {
    s.elems
        .iter()
        .enumerate()
        .filter(|(k, e)| e.tag == tag && e.top == Some(*k))
        .map(|(_, e)| e)
        .collect()
}

/// The joints as (joint, parent link, child link), and where their parent/child values are.
struct JointInfo {
    name: String,
    parent: String,
    child: String,
    parent_value: Range<usize>,
    child_value: Range<usize>,
    elem: Elem,
}

fn joints(s: &Scan, text: &str) -> Vec<JointInfo> {
    top_level(s, "joint")
        .into_iter()
        .map(|j| {
            let value_of = |tag: &str| {
                let a = s
                    .attrs
                    .iter()
                    .find(|a| {
                        let e = &s.elems[a.elem];
                        e.tag == tag && a.name == "link" && j.range.contains(&e.range.start)
                    })
                    .unwrap();
                a.value.clone()
            };
            let (pv, cv) = (value_of("parent"), value_of("child"));
            JointInfo {
                name: j.name.clone().unwrap(),
                parent: text[pv.clone()].to_string(),
                child: text[cv.clone()].to_string(),
                parent_value: pv,
                child_value: cv,
                elem: j.clone(),
            }
        })
        .collect()
}

fn duplicates(text: &str, s: &Scan, _rng: &mut Rng, out: &mut Vec<Case>) {
    let c = "duplicate";
    // Every link and joint declared a second time, right after the first.
    for tag in ["link", "joint", "material"] {
        for e in top_level(s, tag) {
            let name = e.name.clone().unwrap();
            let dup = format!("\n  {}", &text[e.range.clone()]);
            out.push(Case {
                class: c,
                label: format!("{tag} '{name}' twice"),
                text: splice(text, e.range.end..e.range.end, &dup),
                needles: vec![format!("{tag} '{name}'"), "twice".into()],
            });
        }
    }
    // The extension and its elements.
    let lsms = top_level(s, "lsms")[0].clone();
    out.push(Case {
        class: c,
        label: "<lsms> twice".into(),
        text: splice(
            text,
            lsms.range.end..lsms.range.end,
            &format!("\n  {}", &text[lsms.range.clone()]),
        ),
        needles: vec!["<lsms>".into(), "second".into()],
    });
    for (_, e) in elems_with(s, "waist").chain(elems_with(s, "cable")) {
        let label = match &e.name {
            Some(n) => format!("cable name=\"{n}\""),
            None => "waist".into(),
        };
        out.push(Case {
            class: c,
            label: format!("{label} twice"),
            text: splice(
                text,
                e.range.end..e.range.end,
                &format!("\n    {}", &text[e.range.clone()]),
            ),
            needles: vec![label, "twice".into()],
        });
    }
    for (_, e) in elems_with(s, "attach") {
        out.push(Case {
            class: c,
            label: "a second <attach>".into(),
            text: splice(text, e.range.end..e.range.end, &text[e.range.clone()]),
            needles: vec!["attach".into(), "second".into()],
        });
    }
    // Singleton children of joints and links repeated.
    for j in top_level(s, "joint") {
        let name = j.name.clone().unwrap();
        for (_, child) in s
            .elems
            .iter()
            .enumerate()
            .filter(|(_, e)| e.parent.is_some_and(|p| s.elems[p].range == j.range))
        {
            out.push(Case {
                class: c,
                label: format!("joint '{name}' with a second <{}>", child.tag),
                text: splice(
                    text,
                    child.range.end..child.range.end,
                    &text[child.range.clone()],
                ),
                needles: vec![format!("joint '{name}'"), format!("<{}>", child.tag)],
            });
        }
    }
    for (_, e) in elems_with(s, "inertial").chain(elems_with(s, "mass")) {
        let owner = s.elems[e.top.unwrap()].name.clone().unwrap();
        out.push(Case {
            class: c,
            label: format!("link '{owner}' with a second <{}>", e.tag),
            text: splice(text, e.range.end..e.range.end, &text[e.range.clone()]),
            needles: vec![format!("link '{owner}'"), format!("<{}>", e.tag)],
        });
    }
}

fn tree(text: &str, s: &Scan, rng: &mut Rng, out: &mut Vec<Case>) {
    let c = "tree";
    let js = joints(s, text);
    // A joint whose parent or child is not declared.
    for j in &js {
        for (which, range) in [("parent", &j.parent_value), ("child", &j.child_value)] {
            let ghost = format!("ghost_{}", rng.below(1000));
            out.push(Case {
                class: c,
                label: format!("joint '{}' {which} -> undeclared", j.name),
                text: splice(text, range.clone(), &ghost),
                needles: vec![format!("joint '{}'", j.name), ghost],
            });
        }
    }
    // A link deleted while its joints remain.
    for l in top_level(s, "link") {
        let name = l.name.clone().unwrap();
        out.push(Case {
            class: c,
            label: format!("link '{name}' deleted"),
            text: splice(text, l.range.clone(), ""),
            needles: vec![format!("'{name}'")],
        });
    }
    // A joint cycle: a joint's parent moved to one of its own descendants (or its child).
    let children = |link: &str| -> Vec<String> {
        js.iter()
            .filter(|j| j.parent == link)
            .map(|j| j.child.clone())
            .collect()
    };
    for j in &js {
        let mut desc = vec![j.child.clone()];
        let mut k = 0;
        while k < desc.len() {
            let more = children(&desc[k]);
            desc.extend(more);
            k += 1;
        }
        let target = rng.pick(&desc).clone();
        out.push(Case {
            class: c,
            label: format!("joint '{}' parent -> its descendant '{target}'", j.name),
            text: splice(text, j.parent_value.clone(), &target),
            needles: vec!["cycle".into()],
        });
    }
    // Extra roots: links with no parent joint.
    for k in 0..4 {
        let name = format!("stray_{k}_{}", rng.below(100));
        let l = top_level(s, "link")[rng.below(top_level(s, "link").len())].clone();
        out.push(Case {
            class: c,
            label: format!("parentless link '{name}'"),
            text: splice(
                text,
                l.range.start..l.range.start,
                &format!("<link name=\"{name}\"/>\n  "),
            ),
            needles: vec![format!("link '{name}'"), "no parent".into()],
        });
    }
    // 'base' given a parent; a link given two parents.
    let last = js.last().unwrap().elem.range.end;
    out.push(Case {
        class: c,
        label: "base as a child".into(),
        text: splice(
            text,
            last..last,
            "\n  <joint name=\"up\" type=\"fixed\"><parent link=\"arm\"/><child link=\"base\"/></joint>",
        ),
        needles: vec!["joint 'up'".into(), "base".into()],
    });
    for _ in 0..4 {
        let j = rng.pick(&js);
        let p = rng.pick(&js).parent.clone();
        out.push(Case {
            class: c,
            label: format!("'{}' with a second parent '{p}'", j.child),
            text: splice(
                text,
                last..last,
                &format!(
                    "\n  <joint name=\"second\" type=\"fixed\"><parent link=\"{p}\"/><child link=\"{}\"/></joint>",
                    j.child
                ),
            ),
            needles: vec!["joint 'second'".into(), format!("'{}'", j.child)],
        });
    }
    // Not a <robot>.
    let robot = s.elems.iter().find(|e| e.tag == "robot").unwrap();
    for tag in ["robit", "Robot", "sdf", "urdf", "model"] {
        let open = robot.start.start + 1..robot.start.start + 1 + "robot".len();
        let close = robot.inner_end.unwrap() + 2..robot.inner_end.unwrap() + 2 + "robot".len();
        let t = splice(&splice(text, close, tag), open, tag);
        out.push(Case {
            class: c,
            label: format!("root <{tag}>"),
            text: t,
            needles: vec![format!("<{tag}>"), "<robot>".into()],
        });
    }
    for (label, t) in [
        ("empty file", String::new()),
        ("not XML", "this is not a URDF\n".to_string()),
        ("truncated", text[..text.len() / 2].to_string()),
        ("bare root", "<robot name=\"r\"/>".to_string()),
    ] {
        out.push(Case {
            class: c,
            label: label.into(),
            text: t,
            needles: vec![],
        });
    }
}

const JUNK: &[&str] = &[
    "junk", "1.0.0", "0x10", "1,5", "--1", "1e", "½", "1_000", "one", "+-2", "NaNa", "e5", ".",
    "1e+", "0b1", "2m", "#1", "1/2",
];

/// Junk that glued to a number leaves no number.
const GLUE: &[&str] = &["junk", "m", "kg", ",", "_", "x", "#", "..", "e", "e+", "/2"];

fn junk_tokens(text: &str, nums: &[NumAttr], rng: &mut Rng, out: &mut Vec<Case>) {
    let c = "junk token";
    for _ in 0..60 {
        let a = rng.pick(nums);
        let raw = &text[a.attr.value.clone()];
        let mut toks: Vec<String> = raw.split_whitespace().map(String::from).collect();
        let kind = rng.below(5);
        let what = match kind {
            0 => {
                let at = rng.below(toks.len() + 1);
                let j = rng.pick(JUNK).to_string();
                toks.insert(at, j);
                "a junk token inserted"
            }
            1 => {
                let at = rng.below(toks.len());
                toks[at] = rng.pick(JUNK).to_string();
                "a token replaced by junk"
            }
            2 => {
                toks.remove(rng.below(toks.len()));
                "a token removed"
            }
            3 => {
                toks.push(format!("{}", rng.uniform(-1.0, 1.0)));
                "an extra number"
            }
            _ => {
                let at = rng.below(toks.len());
                toks[at] = format!("{}{}", toks[at], rng.pick(GLUE));
                "junk glued to a number"
            }
        };
        // An extension value is one number: no count to break, so make it junk instead.
        let value = if a.lsms && (kind == 2 || kind == 3) {
            format!("{raw} {}", rng.pick(JUNK))
        } else {
            toks.join(" ")
        };
        out.push(Case {
            class: c,
            label: format!("{} {}: {what}: '{value}'", a.needles[0], a.attr.name),
            text: splice(text, a.attr.value.clone(), &value),
            needles: a.needles.clone(),
        });
    }
    // The example.
    let t = text.replace("xyz=\"-0.200000 0 -0.200000\"", "xyz=\"-0.2 junk 0 -0.2\"");
    out.push(Case {
        class: c,
        label: "xyz=\"-0.2 junk 0 -0.2\"".into(),
        text: t,
        needles: vec!["fix_A".into(), "xyz".into(), "junk".into()],
    });
}

fn non_finite(text: &str, nums: &[NumAttr], rng: &mut Rng, out: &mut Vec<Case>) {
    let c = "non-finite";
    let bad = [
        "NaN",
        "nan",
        "inf",
        "-inf",
        "+infinity",
        "1e999",
        "-1e400",
        "Infinity",
    ];
    for _ in 0..30 {
        let a = rng.pick(nums);
        let raw = &text[a.attr.value.clone()];
        let mut toks: Vec<&str> = raw.split_whitespace().collect();
        let at = rng.below(toks.len());
        let b = *rng.pick(&bad);
        toks[at] = b;
        let value = toks.join(" ");
        out.push(Case {
            class: c,
            label: format!("{} {}='{value}'", a.needles[0], a.attr.name),
            text: splice(text, a.attr.value.clone(), &value),
            needles: a.needles.clone(),
        });
    }
}

fn masses(text: &str, s: &Scan, rng: &mut Rng, out: &mut Vec<Case>) {
    let c = "mass";
    for (_, m) in elems_with(s, "mass") {
        let owner = s.elems[m.top.unwrap()].name.clone().unwrap();
        let a = s
            .attrs
            .iter()
            .find(|a| s.elems[a.elem].range == m.range && a.name == "value")
            .unwrap();
        for v in [
            "0".to_string(),
            "-0".to_string(),
            format!("{}", -rng.uniform(1e-6, 50.0)),
            format!("-{}", rng.uniform(1.0, 9.0)),
            "1e-9".to_string(),
            format!("{:e}", rng.uniform(1.0, 9.0) * 1e5),
        ] {
            out.push(Case {
                class: c,
                label: format!("link '{owner}' mass {v}"),
                text: splice(text, a.value.clone(), &v),
                needles: vec![format!("link '{owner}'"), "mass".into()],
            });
        }
    }
}

fn inertias(text: &str, s: &Scan, rng: &mut Rng, out: &mut Vec<Case>) {
    let c = "inertia";
    for (_, e) in elems_with(s, "inertia") {
        let owner = s.elems[e.top.unwrap()].name.clone().unwrap();
        let get = |n: &str| -> f64 {
            let a = s
                .attrs
                .iter()
                .find(|a| s.elems[a.elem].range == e.range && a.name == n)
                .unwrap();
            text[a.value.clone()].parse().unwrap()
        };
        let (ixx, iyy, izz) = (get("ixx"), get("iyy"), get("izz"));
        let mut variants: Vec<[f64; 6]> = vec![
            [0.0; 6],
            [-ixx, iyy, izz, 0.0, 0.0, 0.0],
            [ixx, iyy, -izz, 0.0, 0.0, 0.0],
            [ixx, 0.0, izz, 0.0, 0.0, 0.0],
        ];
        for _ in 0..5 {
            let f = rng.uniform(1.05, 3.0);
            // An off-diagonal term too large for positive definiteness.
            variants.push([ixx, iyy, izz, rng.sign() * f * (ixx * iyy).sqrt(), 0.0, 0.0]);
            // A principal moment larger than the sum of the other two.
            let mut d = [ixx, iyy, izz];
            let k = rng.below(3);
            d[k] = (d[(k + 1) % 3] + d[(k + 2) % 3]) * f;
            variants.push([d[0], d[1], d[2], 0.0, 0.0, 0.0]);
        }
        for v in variants {
            let body = format!(
                "<inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>",
                v[0], v[3], v[4], v[1], v[5], v[2]
            );
            out.push(Case {
                class: c,
                label: format!("link '{owner}' {body}"),
                text: splice(text, e.range.clone(), &body),
                needles: vec![format!("link '{owner}'"), "inertia".into()],
            });
        }
    }
}

fn out_of_range(text: &str, nums: &[NumAttr], rng: &mut Rng, out: &mut Vec<Case>) {
    let c = "out of range";
    for _ in 0..30 {
        let a = rng.pick(nums);
        let raw = &text[a.attr.value.clone()];
        let mut toks: Vec<String> = raw.split_whitespace().map(String::from).collect();
        let at = rng.below(toks.len());
        let exp = if a.lsms {
            rng.below(298) + 11
        } else {
            rng.below(302) + 7
        };
        toks[at] = format!(
            "{}{}e{exp}",
            if rng.sign() > 0.0 { "" } else { "-" },
            1 + rng.below(9)
        );
        let value = toks.join(" ");
        out.push(Case {
            class: c,
            label: format!("{} {}='{value}'", a.needles[0], a.attr.name),
            text: splice(text, a.attr.value.clone(), &value),
            needles: a.needles.clone(),
        });
    }
    // Negative physical values of the extension (the clamp of the motor limits panicked once).
    let lsms: Vec<&NumAttr> = nums.iter().filter(|a| a.lsms).collect();
    for a in lsms {
        let v = format!("-{}", rng.uniform(0.001, 100.0));
        out.push(Case {
            class: c,
            label: format!("{} {}='{v}'", a.needles[0], a.attr.name),
            text: splice(text, a.attr.value.clone(), &v),
            needles: a.needles.clone(),
        });
    }
    // Negative or absurd sizes of visual and collision shapes.
    for a in nums
        .iter()
        .filter(|a| ["cylinder", "sphere", "box"].contains(&a.tag.as_str()))
        .take(12)
    {
        let v = match a.count {
            3 => format!("0.1 -{} 0.1", rng.uniform(0.001, 1.0)),
            _ => format!("-{}", rng.uniform(0.001, 1.0)),
        };
        out.push(Case {
            class: c,
            label: format!("{} {} {}='{v}'", a.needles[0], a.tag, a.attr.name),
            text: splice(text, a.attr.value.clone(), &v),
            needles: a.needles.clone(),
        });
    }
}

/// The points' joints with the index of the off-plane coordinate: y for A–C, z for D–K.
fn plane(text: &str, s: &Scan, rng: &mut Rng, out: &mut Vec<Case>) -> Vec<Case> {
    let c = "off plane";
    let mut accepted = Vec::new();
    for j in joints(s, text) {
        let Some(letter) = j.child.strip_prefix("point_") else {
            continue;
        };
        let k = if "ABC".contains(letter) { 1 } else { 2 };
        let a = s
            .attrs
            .iter()
            .find(|a| {
                let e = &s.elems[a.elem];
                e.tag == "origin" && a.name == "xyz" && j.elem.range.contains(&e.range.start)
            })
            .unwrap();
        let raw = &text[a.value.clone()];
        let mut toks: Vec<String> = raw.split_whitespace().map(String::from).collect();
        for _ in 0..4 {
            let off = rng.sign() * 10f64.powf(rng.uniform(-8.5, -0.5));
            toks[k] = format!("{off:e}");
            out.push(Case {
                class: c,
                label: format!("point {letter} off plane by {off:e} m"),
                text: splice(text, a.value.clone(), &toks.join(" ")),
                needles: vec![format!("point {letter}"), "plane".into()],
            });
        }
        // Within the tolerance: still in the plane.
        toks[k] = format!("{:e}", rng.sign() * 5e-10);
        accepted.push(Case {
            class: c,
            label: format!("point {letter} 5e-10 m off plane (within tolerance)"),
            text: splice(text, a.value.clone(), &toks.join(" ")),
            needles: vec![],
        });
        // A coordinate far beyond any crane (but under the general number bound).
        let mut far = raw.split_whitespace().map(String::from).collect::<Vec<_>>();
        far[0] = format!("{}", rng.sign() * rng.uniform(101.0, 9e5));
        out.push(Case {
            class: "out of range",
            label: format!("point {letter} x = {}", far[0]),
            text: splice(text, a.value.clone(), &far.join(" ")),
            needles: vec![format!("point {letter}"), "xyz".into()],
        });
    }
    accepted
}

fn limits(text: &str, s: &Scan, rng: &mut Rng, out: &mut Vec<Case>) -> Vec<Case> {
    use std::f64::consts::{FRAC_PI_2, TAU};
    let c = "joint limits";
    let mut accepted = Vec::new();
    for (_, l) in elems_with(s, "limit") {
        let joint = s.elems[l.top.unwrap()].name.clone().unwrap();
        let bound = if joint == "waist" { TAU } else { FRAC_PI_2 };
        let attr = |n: &str| {
            s.attrs
                .iter()
                .find(|a| s.elems[a.elem].range == l.range && a.name == n)
                .unwrap()
                .value
                .clone()
        };
        let set = |pairs: &[(&str, String)]| {
            let mut ranges: Vec<(Range<usize>, String)> =
                pairs.iter().map(|(n, v)| (attr(n), v.clone())).collect();
            ranges.sort_by_key(|(r, _)| std::cmp::Reverse(r.start));
            let mut t = text.to_string();
            for (r, v) in ranges {
                t = splice(&t, r, &v);
            }
            t
        };
        let jn = format!("joint '{joint}'");
        for _ in 0..3 {
            let beyond = bound + 10f64.powf(rng.uniform(-3.0, 2.0));
            out.push(Case {
                class: c,
                label: format!("{jn} lower -{beyond}"),
                text: set(&[("lower", format!("{}", -beyond))]),
                needles: vec![jn.clone(), "lower".into()],
            });
            out.push(Case {
                class: c,
                label: format!("{jn} upper {beyond}"),
                text: set(&[("upper", format!("{beyond}"))]),
                needles: vec![jn.clone(), "upper".into()],
            });
        }
        let x = rng.uniform(-0.5, 0.5);
        for (label, lo, hi) in [
            ("equal", x, x),
            ("swapped", 0.5, -0.5),
            ("lower above upper", x + 0.1, x),
        ] {
            out.push(Case {
                class: c,
                label: format!("{jn} limits {label}"),
                text: set(&[("lower", format!("{lo}")), ("upper", format!("{hi}"))]),
                needles: vec![joint.clone(), "lower".into()],
            });
        }
        for what in ["velocity", "acceleration", "effort"] {
            for v in [
                "0".to_string(),
                format!("{}", -rng.uniform(0.01, 10.0)),
                format!("{}", rng.uniform(1.0001e4, 1e6)),
            ] {
                out.push(Case {
                    class: c,
                    label: format!("{jn} {what} {v}"),
                    text: set(&[(what, v.clone())]),
                    needles: vec![joint.clone(), what.into()],
                });
            }
            // Omitted: URDF 1.2 reads that as no limit, which the crane cannot have.
            let r = attr(what);
            let start = text[..r.start].rfind(' ').unwrap();
            out.push(Case {
                class: c,
                label: format!("{jn} without {what}"),
                text: splice(text, start..r.end + 1, ""),
                needles: vec![joint.clone(), what.into()],
            });
        }
        // On the bounds: accepted.
        accepted.push(Case {
            class: c,
            label: format!("{jn} limits ±{bound}"),
            text: set(&[
                ("lower", format!("{}", -bound)),
                ("upper", format!("{bound}")),
                ("velocity", "10000".into()),
            ]),
            needles: vec![],
        });
    }
    // Acceleration limits are read only from URDF 1.2: without the version they are unlimited.
    out.push(Case {
        class: c,
        label: "no version=\"1.2\" (acceleration limits ignored)".into(),
        text: text.replacen(" version=\"1.2\"", "", 1),
        needles: vec!["acceleration".into()],
    });
    accepted
}

fn depth(text: &str, s: &Scan, rng: &mut Rng, out: &mut Vec<Case>) {
    let c = "depth";
    // Places to nest into: the end of the robot, of a link, of a visual, of <lsms>, of a cable.
    let mut places: Vec<usize> = Vec::new();
    for tag in [
        "robot", "link", "visual", "lsms", "cable", "inertial", "joint",
    ] {
        for (_, e) in elems_with(s, tag) {
            if let Some(end) = e.inner_end {
                places.push(end);
            }
        }
    }
    for n in [65usize, 66, 80, 100, 500, 1000, 5000, 20_000, 40_000] {
        for _ in 0..2 {
            let at = *rng.pick(&places);
            let tag = *rng.pick(&["x", "visual", "link", "gazebo", "a"]);
            let mut nest = String::with_capacity(n * (2 * tag.len() + 5));
            for _ in 0..n {
                nest.push('<');
                nest.push_str(tag);
                nest.push('>');
            }
            for _ in 0..n {
                nest.push_str("</");
                nest.push_str(tag);
                nest.push('>');
            }
            out.push(Case {
                class: c,
                label: format!("{n} nested <{tag}> at byte {at}"),
                text: splice(text, at..at, &nest),
                needles: vec!["64".into(), "deep".into()],
            });
        }
    }
    // Too many nodes, though shallow.
    let at = s
        .elems
        .iter()
        .find(|e| e.tag == "robot")
        .unwrap()
        .inner_end
        .unwrap();
    out.push(Case {
        class: "size",
        label: "150000 sibling elements".into(),
        text: splice(text, at..at, &"<x/>".repeat(150_000)),
        needles: vec!["100000".into(), "nodes".into()],
    });
    // Elements with too many attributes, and too many namespace declarations (XML parsers
    // compare attributes pairwise and copy the namespaces in scope per element).
    let c = "size";
    for _ in 0..3 {
        let n = 65 + rng.below(200);
        let attrs: String = (0..n).map(|k| format!(" a{k}=\"{k}\"")).collect();
        out.push(Case {
            class: c,
            label: format!("an element with {n} attributes"),
            text: splice(text, at..at, &format!("<x{attrs}/>")),
            needles: vec![format!("{n} attributes"), "64".into()],
        });
    }
    let attrs: String = (0..1_000_000).map(|k| format!(" a{k}=\"1\"")).collect();
    out.push(Case {
        class: c,
        label: "an element with 1000000 attributes".into(),
        text: splice(text, at..at, &format!("<x{attrs}/>")),
        needles: vec!["1000000 attributes".into()],
    });
    let ns: String = (0..17)
        .map(|k| format!(" xmlns:n{k}=\"urn:{k}\""))
        .collect();
    out.push(Case {
        class: c,
        label: "17 namespace declarations on one element".into(),
        text: splice(text, at..at, &format!("<x{ns}/>")),
        needles: vec!["namespace".into(), "16".into()],
    });
    let nested: String = (0..20)
        .map(|k| format!("<y xmlns:n{k}=\"urn:{k}\">"))
        .collect();
    out.push(Case {
        class: c,
        label: "20 nested elements declaring a namespace each".into(),
        text: splice(text, at..at, &format!("{nested}{}", "</y>".repeat(20))),
        needles: vec!["namespace".into(), "16".into()],
    });
    out.push(Case {
        class: c,
        label: "a 17 MiB comment".into(),
        text: splice(text, at..at, &format!("<!--{}-->", "x".repeat(17 << 20))),
        needles: vec!["bytes".into(), "limit".into()],
    });
    // A DTD (entity expansion) is refused.
    let robot = s
        .elems
        .iter()
        .find(|e| e.tag == "robot")
        .unwrap()
        .start
        .start;
    out.push(Case {
        class: c,
        label: "a DTD with entities".into(),
        text: splice(
            text,
            robot..robot,
            "<!DOCTYPE robot [<!ENTITY a \"aaaaaaaaaa\"><!ENTITY b \"&a;&a;&a;&a;&a;&a;&a;&a;\">]>\n",
        ),
        needles: vec!["DTD".into()],
    });
}

fn structure(text: &str, s: &Scan, rng: &mut Rng, out: &mut Vec<Case>) {
    let c = "structure";
    for j in top_level(s, "joint") {
        let name = j.name.clone().unwrap();
        let a = s
            .attrs
            .iter()
            .find(|a| s.elems[a.elem].range == j.range && a.name == "type")
            .unwrap();
        let t = *rng.pick(&["bogus", "Revolute", "hinge", "", "fixed revolute"]);
        out.push(Case {
            class: c,
            label: format!("joint '{name}' type '{t}'"),
            text: splice(text, a.value.clone(), t),
            needles: vec![format!("joint '{name}'"), "type".into()],
        });
    }
    // A geometry of two shapes, or none.
    for (_, g) in elems_with(s, "geometry").take(6) {
        let owner = s.elems[g.top.unwrap()].name.clone().unwrap();
        let inner = g.start.end..g.inner_end.unwrap();
        out.push(Case {
            class: c,
            label: format!("link '{owner}' geometry with two shapes"),
            text: splice(text, inner.end..inner.end, "<sphere radius=\"0.1\"/>"),
            needles: vec![format!("link '{owner}'"), "shapes".into()],
        });
        out.push(Case {
            class: c,
            label: format!("link '{owner}' empty geometry"),
            text: splice(text, inner, ""),
            needles: vec![format!("link '{owner}'"), "shapes".into()],
        });
    }
    let lsms = top_level(s, "lsms")[0].clone();
    let end = lsms.inner_end.unwrap();
    for (label, insert, needle) in [
        ("unknown <cabel>", "<cabel name=\"A\"/>", "cabel"),
        ("cable C", "<cable name=\"C\" spool=\"point_A\"/>", "'C'"),
        (
            "cable without a name",
            "<cable spool=\"point_A\"/>",
            "cable",
        ),
    ] {
        out.push(Case {
            class: c,
            label: label.into(),
            text: splice(text, end..end, insert),
            needles: vec![needle.into()],
        });
    }
    let first_link = top_level(s, "link")[0].range.start;
    for (label, insert, needle) in [
        (
            "a name with a newline",
            "<link name=\"evil&#10;error: fake\"/>",
            "evil\\nerror",
        ),
        ("a link without a name", "<link/>", "needs a name"),
        ("a link with an empty name", "<link name=\"\"/>", "name"),
    ] {
        out.push(Case {
            class: c,
            label: label.into(),
            text: splice(text, first_link..first_link, insert),
            needles: vec![needle.into()],
        });
    }
    let first_geometry = elems_with(s, "geometry").next().unwrap().1.clone();
    let inner = first_geometry.start.end..first_geometry.inner_end.unwrap();
    out.push(Case {
        class: c,
        label: "an unknown shape".into(),
        text: splice(text, inner, "<blob size=\"1 1 1\"/>"),
        needles: vec!["link 'base'".into(), "blob".into()],
    });
    out.push(Case {
        class: c,
        label: "rpy beside quat_xyzw".into(),
        text: text.replacen(
            "rpy=\"0 0 1.4056476493802699\"",
            "rpy=\"0 0 1.4056476493802699\" quat_xyzw=\"0 0 0 1\"",
            1,
        ),
        needles: vec!["fix_F".into(), "quat_xyzw".into()],
    });
    for v in ["2.0", "1.3", "1", "one.two"] {
        out.push(Case {
            class: c,
            label: format!("version {v}"),
            text: text.replacen("version=\"1.0\">", &format!("version=\"{v}\">"), 1),
            needles: vec!["version".into(), v.into()],
        });
    }
    out.push(Case {
        class: c,
        label: "a robot without a name".into(),
        text: text.replacen("<robot name=\"lsms_l35\"", "<robot", 1),
        needles: vec!["<robot>".into(), "name".into()],
    });
    for j in ["waist", "shoulder", "elbow"] {
        let e = top_level(s, "joint")
            .into_iter()
            .find(|e| e.name.as_deref() == Some(j))
            .unwrap();
        let (_, limit) = elems_with(s, "limit")
            .find(|(_, l)| e.range.contains(&l.range.start))
            .unwrap();
        out.push(Case {
            class: c,
            label: format!("joint '{j}' without <limit>"),
            text: splice(text, limit.range.clone(), ""),
            needles: vec![format!("joint '{j}'"), "<limit>".into()],
        });
    }
    out.push(Case {
        class: c,
        label: "version junk".into(),
        text: text.replacen("version=\"1.0\">", "version=\"1.0 junk\">", 1),
        needles: vec!["version".into()],
    });
    out.push(Case {
        class: c,
        label: "model name with a control character".into(),
        text: text.replacen("model=\"LSMS-L35\"", "model=\"L35&#9;x\"", 1),
        needles: vec!["model".into()],
    });
    out.push(Case {
        class: c,
        label: "zero quaternion".into(),
        text: text.replacen("rpy=\"0 0 1.4056476493802699\"", "quat_xyzw=\"0 0 0 0\"", 1),
        needles: vec!["fix_F".into(), "quat_xyzw".into()],
    });
    out.push(Case {
        class: c,
        label: "NaN quaternion".into(),
        text: text.replacen(
            "rpy=\"0 0 1.4056476493802699\"",
            "quat_xyzw=\"NaN 0 0 1\"",
            1,
        ),
        needles: vec!["fix_F".into(), "quat_xyzw".into()],
    });
    // A joint without its child.
    for j in joints(s, text).into_iter().take(4) {
        let child = s
            .elems
            .iter()
            .find(|e| e.tag == "child" && j.elem.range.contains(&e.range.start))
            .unwrap();
        out.push(Case {
            class: c,
            label: format!("joint '{}' without <child>", j.name),
            text: splice(text, child.range.clone(), ""),
            needles: vec![format!("joint '{}'", j.name), "child".into()],
        });
    }
}

/// The acceleration limits of the reference's `<lsms><joint_limit joint acceleration>`: (joint, the
/// element's text, its value).
fn extension_accels(reference: &str) -> Vec<(String, String, String)> {
    let mut out = Vec::new();
    let mut rest = reference;
    while let Some(k) = rest.find("<joint_limit ") {
        let end = k + rest[k..].find("/>").unwrap() + 2;
        let el = &rest[k..end];
        let get = |name: &str| {
            let a = el.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
            el[a..a + el[a..].find('"').unwrap()].to_string()
        };
        out.push((get("joint"), el.to_string(), get("acceleration")));
        rest = &rest[end..];
    }
    assert_eq!(
        out.len(),
        3,
        "the reference declares three joint acceleration limits"
    );
    out
}

/// The reference as a user's URDF 1.2 file writes it: version 1.2, the acceleration limits in each
/// joint's `<limit acceleration>`, none in `<lsms>`.
pub fn as_urdf_12(reference: &str) -> String {
    // The robot's version (the XML declaration's `version="1.0"?>` comes first).
    let mut t = reference.replacen("version=\"1.0\">", "version=\"1.2\">", 1);
    for (joint, el, v) in extension_accels(reference) {
        t = t.replacen(&el, "", 1);
        let j = t.find(&format!("<joint name=\"{joint}\"")).unwrap();
        let l = j + t[j..].find("<limit ").unwrap();
        let close = l + t[l..].find("/>").unwrap();
        t.insert_str(close, &format!(" acceleration=\"{v}\""));
    }
    t
}

/// The acceleration limits in `<lsms><joint_limit>` (URDF 1.0) and beside URDF 1.2's: missing,
/// repeated, of an unknown joint, not a number, and given twice with different values are refused;
/// the user's 1.2 form and both forms agreeing load.
fn joint_limits(reference: &str, v12: &str, out: &mut Vec<Case>) -> Vec<Case> {
    let c = "joint limits";
    let mut accepted = Vec::new();
    for (joint, el, v) in extension_accels(reference) {
        let jn = format!("joint '{joint}'");
        out.push(Case {
            class: c,
            label: format!("<joint_limit joint=\"{joint}\"> missing in URDF 1.0"),
            text: reference.replacen(&el, "", 1),
            needles: vec![jn.clone(), "acceleration".into(), "joint_limit".into()],
        });
        out.push(Case {
            class: c,
            label: format!("<joint_limit joint=\"{joint}\"> twice"),
            text: reference.replacen(&el, &format!("{el}{el}"), 1),
            needles: vec!["joint_limit".into(), "twice".into()],
        });
        out.push(Case {
            class: c,
            label: format!("<joint_limit joint=\"{joint}\"> not a number"),
            text: reference.replacen(&el, &el.replace(&format!("\"{v}\""), "\"fast\""), 1),
            needles: vec!["joint_limit".into(), "fast".into()],
        });
        // Both forms: they must agree.
        let lsms = v12.find("<lsms ").unwrap();
        let open = lsms + v12[lsms..].find('>').unwrap() + 1;
        let other = format!("{}", v.parse::<f64>().unwrap() * 2.0);
        out.push(Case {
            class: c,
            label: format!("{jn} acceleration given twice, differently"),
            text: splice(
                v12,
                open..open,
                &el.replace(&format!("\"{v}\""), &format!("\"{other}\"")),
            ),
            needles: vec![jn.clone(), "acceleration".into(), "once".into()],
        });
        accepted.push(Case {
            class: c,
            label: format!("{jn} acceleration given in both forms, equal"),
            text: splice(v12, open..open, &el),
            needles: vec![],
        });
    }
    out.push(Case {
        class: c,
        label: "<joint_limit> of an unknown joint".into(),
        text: reference.replacen(
            "<joint_limit joint=\"elbow\"",
            "<joint_limit joint=\"knee\"",
            1,
        ),
        needles: vec!["joint_limit".into(), "knee".into()],
    });
    accepted.push(Case {
        class: c,
        label: "the reference as a user's URDF 1.2 file (<limit acceleration>)".into(),
        text: v12.to_string(),
        needles: vec![],
    });
    accepted
}

/// The corpus of `reference` (the text of `assets/lsms.urdf`) for `seed`: the hostile cases, and
/// the cases that must load (the unmodified reference first).
pub fn cases(reference: &str, seed: u64) -> (Vec<Case>, Vec<Case>) {
    let mut rng = Rng::new(seed);
    let s = scan(reference);
    let nums = number_attrs(&s);
    assert!(nums.len() > 60, "the scanner finds the number attributes");

    let mut cases = Vec::new();
    duplicates(reference, &s, &mut rng, &mut cases);
    tree(reference, &s, &mut rng, &mut cases);
    junk_tokens(reference, &nums, &mut rng, &mut cases);
    let mut accepted = plane(reference, &s, &mut rng, &mut cases);
    // The joint limits as a user's URDF 1.2 file gives them (<limit acceleration>), and the
    // reference's URDF 1.0 form (<lsms><joint_limit acceleration>).
    let v12 = as_urdf_12(reference);
    accepted.extend(limits(&v12, &scan(&v12), &mut rng, &mut cases));
    accepted.extend(joint_limits(reference, &v12, &mut cases));
    depth(reference, &s, &mut rng, &mut cases);
    non_finite(reference, &nums, &mut rng, &mut cases);
    masses(reference, &s, &mut rng, &mut cases);
    inertias(reference, &s, &mut rng, &mut cases);
    out_of_range(reference, &nums, &mut rng, &mut cases);
    structure(reference, &s, &mut rng, &mut cases);
    missing_attrs(reference, &s, &mut rng, &mut cases);
    // An unknown element with 64 attributes (the limit) is ignored, as URDF allows.
    let end = reference.rfind("</robot>").unwrap();
    let attrs: String = (0..64).map(|k| format!(" a{k}=\"{k}\"")).collect();
    accepted.push(Case {
        class: "size",
        label: "an unknown element with 64 attributes (the limit)".into(),
        text: splice(reference, end..end, &format!("<x{attrs}/>")),
        needles: vec![],
    });
    // Nesting within the limit (unknown elements at the top level are ignored, as URDF allows).
    let end = reference.rfind("</robot>").unwrap();
    accepted.push(Case {
        class: "depth",
        label: "60 nested unknown elements (within the limit)".into(),
        text: splice(
            reference,
            end..end,
            &format!("{}{}", "<x>".repeat(60), "</x>".repeat(60)),
        ),
        needles: vec![],
    });
    accepted.insert(
        0,
        Case {
            class: "reference",
            label: "assets/lsms.urdf unmodified".into(),
            text: reference.to_string(),
            needles: vec![],
        },
    );

    (cases, accepted)
}
