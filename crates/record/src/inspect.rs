//! Reading an `.rrd` back: which recordings, entities and rows it holds.

use crate::{RecordError, SIM_TIME};
use rerun::external::re_log_types::StoreKind;
use rerun::{ChunkStore, ChunkStoreConfig};
use std::collections::BTreeMap;
use std::path::Path;

/// The rows of one entity of a recording.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EntityRows {
    /// Temporal rows on `sim_time`.
    pub rows: usize,
    /// Static rows.
    pub static_rows: usize,
    /// The `sim_time` of each temporal row (s), sorted.
    pub times: Vec<f64>,
    /// The scalar values of each temporal row (empty for entities without scalars), in time order.
    pub scalars: Vec<Vec<f64>>,
    /// The texts of each row (text logs and documents), in time order.
    pub texts: Vec<String>,
}

/// One recording of an `.rrd` file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RecordingContents {
    /// The recording's id.
    pub id: String,
    /// Rows per entity path (e.g. `plots/angles`).
    pub entities: BTreeMap<String, EntityRows>,
}

/// One temporal row: time (ns), scalars, text.
type Row = (i64, Option<Vec<f64>>, Option<String>);

/// Read every data recording (not blueprints) of an `.rrd` file, in the file's order of store ids.
pub fn read_rrd(path: &Path) -> Result<Vec<RecordingContents>, RecordError> {
    let mut f =
        std::fs::File::open(path).map_err(|e| RecordError(format!("{}: {e}", path.display())))?;
    let stores = ChunkStore::from_rrd_reader(&ChunkStoreConfig::ALL_DISABLED, &mut f)
        .map_err(|e| RecordError(format!("{}: {e:#}", path.display())))?;
    let timeline = rerun::TimelineName::from(SIM_TIME);
    let scalar_c = rerun::Scalars::descriptor_scalars().component;
    let text_c = rerun::TextLog::descriptor_text().component;
    let doc_c = rerun::TextDocument::descriptor_text().component;
    let mut out = Vec::new();
    for (id, store) in stores {
        if id.kind() != StoreKind::Recording {
            continue;
        }
        let mut rows: BTreeMap<String, Vec<Row>> = BTreeMap::new();
        let mut statics: BTreeMap<String, usize> = BTreeMap::new();
        for chunk in store.iter_physical_chunks() {
            let path = chunk.entity_path().to_string();
            let path = path.trim_start_matches('/').to_string();
            if chunk.is_static() {
                *statics.entry(path).or_default() += chunk.num_rows();
                continue;
            }
            let Some(times) = chunk.timelines().get(&timeline) else {
                continue;
            };
            let times = times.times_raw().to_vec();
            let scal: Vec<Vec<f64>> = chunk
                .iter_slices::<f64>(scalar_c)
                .map(|s| s.to_vec())
                .collect();
            let mut txt: Vec<String> = chunk
                .iter_slices::<String>(text_c)
                .map(|s| {
                    s.iter()
                        .map(|x| x.to_string())
                        .collect::<Vec<_>>()
                        .join(" ")
                })
                .collect();
            if txt.is_empty() {
                txt = chunk
                    .iter_slices::<String>(doc_c)
                    .map(|s| {
                        s.iter()
                            .map(|x| x.to_string())
                            .collect::<Vec<_>>()
                            .join(" ")
                    })
                    .collect();
            }
            let e = rows.entry(path).or_default();
            for (k, t) in times.iter().enumerate() {
                e.push((*t, scal.get(k).cloned(), txt.get(k).cloned()));
            }
        }
        let mut entities: BTreeMap<String, EntityRows> = BTreeMap::new();
        for (path, n) in statics {
            entities.entry(path).or_default().static_rows = n;
        }
        for (path, mut r) in rows {
            r.sort_by_key(|x| x.0);
            let e = entities.entry(path).or_default();
            e.rows = r.len();
            e.times = r.iter().map(|x| x.0 as f64 * 1e-9).collect();
            e.scalars = r.iter().filter_map(|x| x.1.clone()).collect();
            e.texts = r.iter().filter_map(|x| x.2.clone()).collect();
        }
        out.push(RecordingContents {
            id: id.recording_id().to_string(),
            entities,
        });
    }
    Ok(out)
}
