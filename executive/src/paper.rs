//! The paper's tables, embedded, for reports that put the project's figures
//! beside the paper's (`data/paper_tables.json`, a copy of
//! `shared/paper/tables.json`).
//!
//! Owns parsing that file; nothing else.

use std::collections::BTreeMap;

use serde::Deserialize;

const TABLES_JSON: &str = include_str!("../data/paper_tables.json");

/// One table: named rows of figures; `null` is the paper's "N/A".
#[derive(Clone, Debug, Deserialize)]
pub struct Table {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows by id.
    pub rows: BTreeMap<String, Vec<Option<f64>>>,
}

/// The tables the reports use.
#[derive(Clone, Debug, Deserialize)]
pub struct PaperTables {
    /// Table 4: FDSM parameter sensitivity.
    #[serde(rename = "table4_sensitivity")]
    pub sensitivity: Table,
    /// Table 5: control force variances per controller.
    #[serde(rename = "table5_force_variance_N2")]
    pub force_variance: Table,
    /// Table 6: control torque variances per controller.
    #[serde(rename = "table6_torque_variance_N2m2")]
    pub torque_variance: Table,
}

impl PaperTables {
    /// The embedded tables.
    ///
    /// # Errors
    /// Only if the embedded file is malformed, which a test rules out.
    pub fn load() -> serde_json::Result<Self> {
        serde_json::from_str(TABLES_JSON)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_tables_parse_and_hold_the_original_row() {
        let t = PaperTables::load().expect("embedded tables parse");
        let original = &t.sensitivity.rows["original"];
        assert_eq!(original.len(), 7);
        assert_eq!(original[1], Some(0.79));
        assert_eq!(t.sensitivity.rows["k1=1"][1], None);
        assert_eq!(t.force_variance.rows.len(), 4);
    }
}
