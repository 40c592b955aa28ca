//! Tables of text cells with a header, as the CSV files hold them: one row per mission (cell,
//! the config values of the cell, seed, every scalar metric, every agent's books). A run and a
//! merge of shards both compute their statistics from these same cells, so they agree to the bit.

use hgmp_model::messages::Role;
use hgmp_model::metrics::{AgentReport, CommsReport, MissionReport, Report};

use crate::error::LabError;
use crate::gathers::GatherTimes;

/// A table: named columns, rows of text (empty text: no value), sorted by its key columns.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub name: String,
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
    /// How many leading columns are the (whole-number) sort key, e.g. `cell`, `seed`.
    pub keys: usize,
}

/// A number as it goes into a cell: Rust's shortest text that reads back to the same bits.
pub fn num(v: f64) -> String {
    format!("{v}")
}

impl Table {
    /// The index of column `name`.
    pub fn column(&self, name: &str) -> Result<usize, LabError> {
        self.header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| self.error(format!("no column `{name}`")))
    }

    fn error(&self, reason: String) -> LabError {
        LabError::Table {
            table: self.name.clone(),
            reason,
        }
    }

    /// The number in column `col` of `row`.
    pub fn f64_at(&self, row: usize, col: usize) -> Result<f64, LabError> {
        let text = &self.rows[row][col];
        text.parse().map_err(|_| {
            self.error(format!(
                "row {} column `{}`: `{text}` is not a number",
                row + 1,
                self.header[col]
            ))
        })
    }

    /// The whole number in column `col` of `row`.
    pub fn u64_at(&self, row: usize, col: usize) -> Result<u64, LabError> {
        let text = &self.rows[row][col];
        text.parse().map_err(|_| {
            self.error(format!(
                "row {} column `{}`: `{text}` is not a whole number",
                row + 1,
                self.header[col]
            ))
        })
    }

    /// Column `name` over `rows`, as numbers.
    pub fn f64s(&self, name: &str, rows: &[usize]) -> Result<Vec<f64>, LabError> {
        let col = self.column(name)?;
        rows.iter().map(|&r| self.f64_at(r, col)).collect()
    }

    /// The ids of the agents of `role` that have columns, in id order.
    pub fn agent_ids(&self, role: Role) -> Vec<u32> {
        let prefix = role.name();
        let mut ids: Vec<u32> = self
            .header
            .iter()
            .filter_map(|h| h.strip_prefix(prefix)?.strip_suffix("_eta")?.parse().ok())
            .collect();
        ids.sort_unstable();
        ids
    }

    /// Sort the rows by their key columns (as whole numbers); stable.
    pub fn sort(&mut self) -> Result<(), LabError> {
        let mut keyed = Vec::with_capacity(self.rows.len());
        for r in 0..self.rows.len() {
            let key: Vec<u64> = (0..self.keys)
                .map(|c| self.u64_at(r, c))
                .collect::<Result<_, _>>()?;
            keyed.push(key);
        }
        let mut order: Vec<usize> = (0..self.rows.len()).collect();
        order.sort_by(|&a, &b| keyed[a].cmp(&keyed[b]));
        let mut rows = std::mem::take(&mut self.rows);
        self.rows = order
            .iter()
            .map(|&i| std::mem::take(&mut rows[i]))
            .collect();
        Ok(())
    }

    /// The CSV text, header first.
    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        let write = |w: &mut csv::Writer<Vec<u8>>, rec: &[String]| {
            w.write_record(rec).expect("writing to memory cannot fail");
        };
        write(&mut w, &self.header);
        for row in &self.rows {
            write(&mut w, row);
        }
        let bytes = w.into_inner().expect("writing to memory cannot fail");
        String::from_utf8(bytes).expect("the cells are UTF-8")
    }

    /// Read a table from CSV text (as `to_csv` writes it).
    pub fn from_csv(name: &str, text: &str, keys: usize) -> Result<Table, String> {
        let mut r = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(text.as_bytes());
        let mut records = r.records();
        let header: Vec<String> = match records.next() {
            Some(h) => h
                .map_err(|e| e.to_string())?
                .iter()
                .map(String::from)
                .collect(),
            None => return Err("empty file (no header row)".into()),
        };
        let mut rows = Vec::new();
        for rec in records {
            let rec = rec.map_err(|e| e.to_string())?;
            if rec.len() != header.len() {
                return Err(format!(
                    "a row has {} cells, the header {}",
                    rec.len(),
                    header.len()
                ));
            }
            rows.push(rec.iter().map(String::from).collect());
        }
        if header.len() < keys {
            return Err(format!("expected at least {keys} key columns"));
        }
        Ok(Table {
            name: name.to_owned(),
            header,
            rows,
            keys,
        })
    }
}

/// The scalar metrics of a mission, as (column, text); everything but the per-tick series and
/// the seed (which has its own column).
pub fn mission_columns(m: &MissionReport) -> Vec<(&'static str, String)> {
    let u = |v: u32| v.to_string();
    let blank = CommsReport::default();
    let comms = m.comms.as_ref().unwrap_or(&blank);
    vec![
        ("scheme", m.scheme.clone()),
        ("ticks", u(m.ticks)),
        ("gamma_t", u(m.gamma_t)),
        ("cost_total", num(m.cost_total)),
        ("eta_t", num(m.eta_t)),
        ("gathered", u(m.gathered)),
        ("agreements", u(m.agreements)),
        ("bargains", u(m.bargains)),
        ("auctions", u(m.auctions)),
        ("offers_sent", u(m.offers_sent)),
        ("rejected_offers", u(m.rejected_offers)),
        ("failed_auctions", u(m.failed_auctions)),
        ("dropped_tasks", u(m.dropped_tasks)),
        ("dropped_unprofitable", u(m.dropped_unprofitable)),
        ("dropped_patience", u(m.dropped_patience)),
        ("tasks_spawned", u(m.tasks_spawned)),
        ("agents_lost", u(m.agents_lost)),
        ("tasks_returned", u(m.tasks_returned)),
        ("agents_rejoined", u(m.agents_rejoined)),
        ("tasks_recovered", u(m.tasks_recovered)),
        ("distance_hunters", num(m.distance_hunters)),
        ("distance_gatherers", num(m.distance_gatherers)),
        ("distance_generalists", num(m.distance_generalists)),
        (
            "unattributed_hunter_distance",
            num(m.unattributed_hunter_distance),
        ),
        ("board_wait_mean", num(m.board_wait_mean)),
        ("board_wait_max", u(m.board_wait_max)),
        ("authors_score", num(m.authors_score)),
        ("incentive_hunters", num(m.incentive_hunters)),
        ("incentive_gatherers", num(m.incentive_gatherers)),
        ("invalid_messages", u(m.invalid_messages)),
        // SPEC section 12; a report without its `comms` section (written before perfect networks
        // counted their messages) counts 0.
        ("comms_timeouts", u(comms.timeouts)),
        ("comms_voided", u(comms.voided)),
        ("messages_sent", u(comms.total.sent)),
        ("messages_delivered", u(comms.total.delivered)),
        ("messages_late", u(comms.total.late)),
        ("messages_lost", u(comms.total.lost)),
        ("messages_out_of_range", u(comms.total.out_of_range)),
    ]
}

/// The fields of an agent's line, as (suffix, text): column `hunter0_eta` is hunter 0's eta.
pub fn agent_columns(a: &AgentReport) -> Vec<(&'static str, String)> {
    vec![
        ("tasks", a.tasks.to_string()),
        ("cost", num(a.cost)),
        ("eta", num(a.eta)),
        ("distance", num(a.distance)),
        ("unattributed", num(a.unattributed)),
        ("incentive", num(a.incentive)),
        ("utility", num(a.utility)),
        ("authors_score", num(a.authors_score)),
    ]
}

/// One mission of a table: its cell, the cell's config values (key, text) and faults, seed and
/// report, and its tasks' times if it was watched.
pub struct MissionRow<'a> {
    pub cell: usize,
    pub settings: &'a [(String, String)],
    /// The cell's faults (`--fault` text) and restart policy (`None`: no faults).
    pub faults: &'a [String],
    pub restart: Option<&'a str>,
    pub seed: u64,
    pub report: &'a Report,
    pub gathers: Option<&'a GatherTimes>,
}

/// The columns of the gathered tasks' times, after the mission's metrics when the experiment
/// watches its missions (empty cells where a runtime could not watch one).
pub const GATHER_COLUMNS: [&str; 3] = [
    "detect_to_gather_mean",
    "detect_to_gather_median",
    "spawn_to_gather_mean",
];

fn gather_cells(g: Option<&GatherTimes>) -> [String; 3] {
    match g {
        Some(g) => [g.detect_mean, g.detect_median, g.spawn_mean].map(num),
        None => Default::default(),
    }
}

/// The per-mission table: `cell`, `seed`, the config keys that vary (in order of first
/// appearance), `faults` and `restart` if any cell has faults, the mission's metrics (with the tasks' times if `watched`), then every agent's
/// columns by role, id and field.
pub fn mission_table(name: &str, rows: &[MissionRow<'_>], watched: bool) -> Table {
    let metrics: Vec<&str> = mission_columns(&MissionReport::default())
        .iter()
        .map(|c| c.0)
        .collect();
    let mut keys: Vec<&str> = Vec::new();
    let mut agents: Vec<(Role, u32)> = Vec::new();
    for r in rows {
        for (k, _) in r.settings {
            // `scheme` is also a metric column, with the same value.
            if !keys.contains(&k.as_str()) && !metrics.contains(&k.as_str()) {
                keys.push(k);
            }
        }
        for a in &r.report.agents {
            if !agents.contains(&(a.role, a.id)) {
                agents.push((a.role, a.id));
            }
        }
    }
    agents.sort_unstable();
    let fields: Vec<&str> = agent_columns(&blank_agent()).iter().map(|c| c.0).collect();
    let mut header: Vec<String> = vec!["cell".into(), "seed".into()];
    header.extend(keys.iter().map(|k| k.to_string()));
    let faulted = rows.iter().any(|r| r.restart.is_some());
    if faulted {
        header.extend(["faults".to_string(), "restart".to_string()]);
    }
    header.extend(metrics.iter().map(|c| c.to_string()));
    if watched {
        header.extend(GATHER_COLUMNS.iter().map(|c| c.to_string()));
    }
    for (role, id) in &agents {
        header.extend(fields.iter().map(|f| format!("{}{id}_{f}", role.name())));
    }
    let body = rows
        .iter()
        .map(|r| {
            let mut row = vec![r.cell.to_string(), r.seed.to_string()];
            for k in &keys {
                let v = r.settings.iter().find(|(key, _)| key == k);
                row.push(v.map(|(_, v)| v.clone()).unwrap_or_default());
            }
            if faulted {
                row.push(r.faults.join("; "));
                row.push(r.restart.unwrap_or_default().to_string());
            }
            row.extend(mission_columns(&r.report.mission).into_iter().map(|c| c.1));
            if watched {
                row.extend(gather_cells(r.gathers));
            }
            for (role, id) in &agents {
                match r
                    .report
                    .agents
                    .iter()
                    .find(|a| a.role == *role && a.id == *id)
                {
                    Some(a) => row.extend(agent_columns(a).into_iter().map(|c| c.1)),
                    None => row.extend(fields.iter().map(|_| String::new())),
                }
            }
            row
        })
        .collect();
    Table {
        name: name.to_owned(),
        header,
        rows: body,
        keys: 2,
    }
}

fn blank_agent() -> AgentReport {
    AgentReport {
        role: Role::Hunter,
        id: 0,
        tasks: 0,
        cost: 0.0,
        eta: 0.0,
        distance: 0.0,
        unattributed: 0.0,
        incentive: 0.0,
        utility: 0.0,
        authors_score: 0.0,
        alive: true,
        lost_at: None,
        rejoined_at: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_scalar_metric_has_a_column() {
        let m = serde_json::to_value(MissionReport::default()).unwrap();
        let cols: Vec<&str> = mission_columns(&MissionReport::default())
            .iter()
            .map(|c| c.0)
            .collect();
        for key in m.as_object().unwrap().keys() {
            if key != "eta_t_per_tick" && key != "seed" && key != "comms" {
                assert!(cols.contains(&key.as_str()), "no column for `{key}`");
            }
        }
        let a = serde_json::to_value(blank_agent()).unwrap();
        let fields: Vec<&str> = agent_columns(&blank_agent()).iter().map(|c| c.0).collect();
        // Whether the runtime lost an agent is no metric of the model: experiments lose none.
        let runtime = ["alive", "lost_at", "rejoined_at"];
        for key in a.as_object().unwrap().keys() {
            if key != "role" && key != "id" && !runtime.contains(&key.as_str()) {
                assert!(
                    fields.contains(&key.as_str()),
                    "no column for agent `{key}`"
                );
            }
        }
    }

    #[test]
    fn csv_round_trips_and_sorts_by_keys() {
        let mut t = Table {
            name: "t".into(),
            header: ["cell", "seed", "x"].map(String::from).to_vec(),
            rows: vec![
                ["1", "0", "a,b"].map(String::from).to_vec(),
                ["0", "10", "0.1"].map(String::from).to_vec(),
                ["0", "9", "inf"].map(String::from).to_vec(),
            ],
            keys: 2,
        };
        let back = Table::from_csv("t", &t.to_csv(), 2).unwrap();
        assert_eq!(back, t);
        t.sort().unwrap();
        let order: Vec<&str> = t.rows.iter().map(|r| r[1].as_str()).collect();
        assert_eq!(order, ["9", "10", "0"]);
        assert_eq!(t.f64_at(0, 2).unwrap(), f64::INFINITY);
        assert_eq!(num(0.1 + 0.2).parse::<f64>().unwrap(), 0.1 + 0.2);
    }
}
