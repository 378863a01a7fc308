//! The top level of a GeoJSON `FeatureCollection`, read the same way by the station and the
//! building readers: the members are kept as checked raw text (not parsed into a tree) and each
//! feature is parsed on its own when it is read, so that the memory taken is about the text's,
//! not the several times more of a whole parse tree.

use std::collections::BTreeMap;

use serde_json::value::RawValue;
use serde_json::Value;

/// Where and why a text is not the JSON a reader wants (line and column 0: the whole document).
pub(crate) struct JsonFault {
    pub line: usize,
    pub column: usize,
    pub reason: String,
}

impl JsonFault {
    fn whole(reason: &str) -> JsonFault {
        JsonFault {
            line: 0,
            column: 0,
            reason: reason.to_string(),
        }
    }
}

/// A `FeatureCollection`'s top-level members.
pub(crate) struct Collection<'a> {
    members: BTreeMap<String, &'a RawValue>,
}

/// The top level of `text` (a leading byte-order mark allowed), which must be a
/// `FeatureCollection`.
pub(crate) fn feature_collection(text: &str) -> Result<Collection<'_>, JsonFault> {
    let text = crate::text::strip_bom(text);
    let not_a_collection =
        || JsonFault::whole("the top-level object must have \"type\": \"FeatureCollection\"");
    let members: BTreeMap<String, &RawValue> =
        serde_json::from_str(text).map_err(|e| match e.classify() {
            serde_json::error::Category::Data => not_a_collection(),
            _ => JsonFault {
                line: e.line(),
                column: e.column(),
                reason: e.to_string(),
            },
        })?;
    let collection = Collection { members };
    if collection.member("type").as_ref().and_then(Value::as_str) != Some("FeatureCollection") {
        return Err(not_a_collection());
    }
    Ok(collection)
}

impl<'a> Collection<'a> {
    /// The member `name`, parsed (`None` when it is missing).
    pub(crate) fn member(&self, name: &str) -> Option<Value> {
        self.members
            .get(name)
            .and_then(|raw| serde_json::from_str(raw.get()).ok())
    }

    /// The features, each as raw text.
    pub(crate) fn features(&self) -> Result<Vec<&'a RawValue>, JsonFault> {
        self.members
            .get("features")
            .and_then(|raw| serde_json::from_str(raw.get()).ok())
            .ok_or_else(|| JsonFault::whole("\"features\" must be an array"))
    }

    /// The `crs` member when it names a system other than WGS84 longitude and latitude (RFC 7946
    /// has no `crs`; an older file may name one, e.g. EPSG:3857, whose numbers are not degrees):
    /// its name, quoted, or the member itself.
    pub(crate) fn foreign_crs(&self) -> Option<String> {
        let crs = self.member("crs").filter(|c| !c.is_null())?;
        let name = crs
            .pointer("/properties/name")
            .and_then(Value::as_str)
            .unwrap_or("");
        let wgs84 = ["CRS84", "EPSG::4326", "EPSG:4326"]
            .iter()
            .any(|w| name.to_ascii_uppercase().ends_with(w));
        (!wgs84).then(|| {
            if name.is_empty() {
                crs.to_string()
            } else {
                format!("{name:?}")
            }
        })
    }
}
