//! Checks on perception messages that serde cannot make: finite numbers, positive sizes,
//! unique and key-safe ids, bounded and printable names, the object-count limit.

use std::collections::BTreeSet;

use clearway_proto::{ErrorCode, ErrorMsg, ObjectMsg, SceneMsg, ShapeMsg, TableMsg};

fn invalid(message: String) -> ErrorMsg {
    ErrorMsg { code: ErrorCode::InvalidValue, message }
}

fn finite(what: impl std::fmt::Display, values: &[f64]) -> Result<(), ErrorMsg> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(v) => Err(invalid(format!("{what} has a non-finite number ({v})"))),
        None => Ok(()),
    }
}

/// Longest id, label, attribute name or attribute value, in characters: names are words
/// a person says in a command, and ids are key-expression chunks.
pub const MAX_NAME_CHARS: usize = 128;

/// Whether `c` is invisible or moves text around: control characters, line and paragraph
/// separators, zero-width characters and joiners, soft hyphens, fillers, the object
/// replacement character and the bidirectional controls. Names with them look like other
/// names in logs and commands, so they are refused, and the command parser splits words at
/// them (copied text carries them between words). This refuses the joiners that Persian
/// words and emoji sequences use too: an id or label is a word said in a command.
pub(crate) fn is_invisible(c: char) -> bool {
    c.is_control()
        || matches!(
            c,
            '\u{00AD}'
                | '\u{034F}'
                | '\u{061C}'
                | '\u{115F}'
                | '\u{1160}'
                | '\u{17B4}'
                | '\u{17B5}'
                | '\u{180E}'
                | '\u{200B}'..='\u{200F}'
                | '\u{2028}'..='\u{202E}'
                | '\u{2060}'..='\u{2069}'
                | '\u{3164}'
                | '\u{FEFF}'
                | '\u{FFA0}'
                | '\u{FFFC}'
        )
}

/// Checks a name (`what` says which) for length, invisible characters and composition: ids,
/// labels, attributes and executor names all follow these rules.
pub(crate) fn printable_name(what: impl std::fmt::Display, name: &str) -> Result<(), ErrorMsg> {
    let chars = name.chars().count();
    if chars > MAX_NAME_CHARS {
        let head: String = name.chars().take(24).collect();
        return Err(invalid(format!("{what} {head:?}... has {chars} characters; the limit is {MAX_NAME_CHARS}")));
    }
    if let Some(c) = name.chars().find(|&c| is_invisible(c)) {
        return Err(invalid(format!("{what} {name:?} contains the invisible character U+{:04X}", c as u32)));
    }
    // "café" written with a combining accent looks like the composed "café" in every log and
    // message, yet would be another name: names are taken composed only (commands are
    // composed before they are read), so that names that look alike are one name.
    if !unicode_normalization::is_nfc(name) {
        let composed: String = unicode_normalization::UnicodeNormalization::nfc(name).collect();
        return Err(invalid(format!(
            "{what} {name:?} is not in Unicode normal form C (composed characters): send it as {composed:?}, which looks the same"
        )));
    }
    Ok(())
}

/// Checks one object on its own.
pub fn validate_object(object: &ObjectMsg) -> Result<(), ErrorMsg> {
    printable_name("object id", &object.id)?;
    if object.id.is_empty() || object.id.contains(['/', '*', '$', '?', '#']) || object.id.trim() != object.id || object.id.starts_with('@') {
        // '@' starts a verbatim chunk in Zenoh: `perception/objects/*` does not match
        // `perception/objects/@x`, so the object's own updates would never arrive.
        return Err(invalid(format!(
            "object id {:?} must be non-empty, without surrounding spaces, free of '/', '*', '$', '?', '#' and not start with '@'",
            object.id
        )));
    }
    printable_name(format_args!("object {:?}: label", object.id), &object.label)?;
    if object.label.trim().is_empty() {
        return Err(invalid(format!("object {:?} has an empty label", object.id)));
    }
    for (key, value) in &object.attributes {
        printable_name(format_args!("object {:?}: attribute name", object.id), key)?;
        printable_name(format_args!("object {:?}: attribute {key:?}", object.id), value)?;
        if key.trim().is_empty() || value.trim().is_empty() {
            return Err(invalid(format!("object {:?}: attribute {key:?} = {value:?} needs a name and a value", object.id)));
        }
    }
    // The context is formatted only for an error: a scene of a thousand valid objects makes
    // none of these strings.
    let what = format_args!("object {:?}", object.id);
    finite(format_args!("{what} position"), &object.position)?;
    if let Some(stamp) = object.stamp {
        finite(format_args!("{what} stamp"), &[stamp])?;
    }
    match &object.shape {
        ShapeMsg::Cylinder { radius, height } => {
            finite(format_args!("{what} shape"), &[*radius, *height])?;
            if *radius <= 0.0 || *height <= 0.0 {
                return Err(invalid(format!("{what}: cylinder radius {radius} and height {height} must be > 0")));
            }
        }
        ShapeMsg::Box { size, yaw } => {
            finite(format_args!("{what} shape"), &[size[0], size[1], size[2], *yaw])?;
            if size.iter().any(|s| *s <= 0.0) {
                return Err(invalid(format!("{what}: box size {size:?} must be > 0 on every axis")));
            }
        }
    }
    Ok(())
}

/// Checks a table.
pub fn validate_table(table: &TableMsg) -> Result<(), ErrorMsg> {
    finite("table", &[table.x[0], table.x[1], table.y[0], table.y[1], table.thickness])?;
    if table.x[0] >= table.x[1] || table.y[0] >= table.y[1] || table.thickness <= 0.0 {
        return Err(invalid(format!(
            "table x {:?} and y {:?} must be [min, max] with min < max, thickness {} > 0",
            table.x, table.y, table.thickness
        )));
    }
    Ok(())
}

/// Checks a full scene: every object, unique ids, at most `max_objects` objects.
pub fn validate_scene(scene: &SceneMsg, max_objects: usize) -> Result<(), ErrorMsg> {
    if scene.objects.len() > max_objects {
        return Err(ErrorMsg {
            code: ErrorCode::PayloadTooLarge,
            message: format!("the scene has {} objects; the limit is {max_objects}", scene.objects.len()),
        });
    }
    if let Some(stamp) = scene.stamp {
        finite("scene stamp", &[stamp])?;
    }
    if let Some(table) = &scene.table {
        validate_table(table)?;
    }
    let mut ids = BTreeSet::new();
    for object in &scene.objects {
        validate_object(object)?;
        if !ids.insert(object.id.as_str()) {
            return Err(invalid(format!("object id {:?} appears more than once in the scene", object.id)));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::service::test_objects::cylinder_at;

    fn cyl(id: &str) -> ObjectMsg {
        cylinder_at(id, "cup", 0.6, 0.0)
    }

    #[test]
    fn good_objects_pass_and_bad_ones_say_why() {
        assert!(validate_object(&cyl("a")).is_ok());
        let mut o = cyl("a");
        o.position[1] = f64::INFINITY;
        assert!(validate_object(&o).unwrap_err().message.contains("non-finite"));
        let mut o = cyl("a");
        o.shape = ShapeMsg::Cylinder { radius: -0.1, height: 0.1 };
        assert!(validate_object(&o).unwrap_err().message.contains("> 0"));
        let mut o = cyl("a");
        o.shape = ShapeMsg::Box { size: [0.1, 0.0, 0.1], yaw: 0.0 };
        assert_eq!(validate_object(&o).unwrap_err().code, ErrorCode::InvalidValue);
        assert!(validate_object(&cyl("a/b")).is_err());
        assert!(validate_object(&cyl("")).is_err());
        assert!(validate_object(&cyl("@cup")).unwrap_err().message.contains("not start with '@'"));
        assert!(validate_object(&cyl("cup@2")).is_ok());
        let mut o = cyl("a");
        o.label = " ".into();
        assert!(validate_object(&o).is_err());
        let o = ObjectMsg { stamp: Some(f64::NAN), ..cyl("a") };
        assert!(validate_object(&o).unwrap_err().message.contains("object \"a\" stamp has a non-finite number"));
    }

    #[test]
    fn long_names_and_invisible_characters_are_refused() {
        let long = validate_object(&cyl(&"x".repeat(10_000))).unwrap_err();
        assert!(long.message.contains("10000 characters; the limit is 128"), "{}", long.message);
        for id in ["a\nb", "a\u{0}b", "a\tb", "cup\u{200B}", "\u{202E}puc", "c\u{061C}d", "\u{3164}", "a\u{2028}b", "a\u{FFFC}"] {
            let e = validate_object(&cyl(id)).unwrap_err();
            assert!(e.message.contains("invisible character U+"), "{id:?}: {}", e.message);
        }
        let mut o = cyl("a");
        o.label = "cup".repeat(100);
        assert!(validate_object(&o).unwrap_err().message.contains("label"));
        let mut o = cyl("a");
        o.attributes.insert("color".into(), "gre\u{200D}en".into());
        assert!(validate_object(&o).unwrap_err().message.contains("attribute \"color\""));
        assert!(validate_object(&cyl("tasse_à_thé")).is_ok(), "non-ASCII letters are fine");
        // Decomposed names look like composed ones: refused, with the composed spelling.
        let e = validate_object(&cyl("cafe\u{301}")).unwrap_err();
        assert!(e.message.contains("is not in Unicode normal form C") && e.message.contains("send it as \"café\""), "{}", e.message);
        let mut o = cyl("a");
        o.attributes.insert("color".into(), "gru\u{308}n".into());
        assert!(validate_object(&o).unwrap_err().message.contains("normal form C"));
        assert!(validate_object(&cyl("ﬁ_cup")).is_ok(), "a ligature is composed already");
        let mut o = cyl("a");
        o.attributes.insert("color".into(), " ".into());
        assert!(validate_object(&o).unwrap_err().message.contains("needs a name and a value"));
    }

    #[test]
    fn scenes_refuse_duplicates_and_too_many_objects() {
        let scene = SceneMsg { objects: vec![cyl("a"), cyl("b"), cyl("a")], table: None, seq: None, stamp: None };
        assert!(validate_scene(&scene, 10).unwrap_err().message.contains("\"a\" appears more than once"));
        let scene = SceneMsg { objects: vec![cyl("a"), cyl("b")], table: None, seq: None, stamp: None };
        assert!(validate_scene(&scene, 2).is_ok());
        assert_eq!(validate_scene(&scene, 1).unwrap_err().code, ErrorCode::PayloadTooLarge);
        let scene = SceneMsg {
            objects: vec![],
            table: Some(TableMsg { x: [1.0, 0.3], y: [-0.8, 0.8], thickness: 0.05 }),
            seq: None,
            stamp: None,
        };
        assert!(validate_scene(&scene, 1).is_err());
    }
}
