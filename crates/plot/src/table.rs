//! [`RunTable`]: a run's CSV read into named columns, and the columns a
//! figure picks by the names the CSV gives them.

use super::*;

/// A run's CSV as columns.
#[derive(Clone, Debug, PartialEq)]
pub struct RunTable {
    /// Column names, in file order.
    pub columns: Vec<String>,
    /// Values per column (same order as `columns`).
    pub values: Vec<Vec<f64>>,
}

impl RunTable {
    /// Parse a CSV with a header row; errors name the line and column.
    pub fn parse(text: &str) -> Result<Self, PlotError> {
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
        let (_, header) =
            lines.next().ok_or_else(|| PlotError::Csv("empty file: expected a header row".into()))?;
        let columns: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
        if columns.first().map(String::as_str) != Some(columns::TIME) {
            return Err(PlotError::Csv(format!(
                "line 1: expected a serpens run CSV whose first column is `t`, found `{}`",
                columns[0]
            )));
        }
        let mut values = vec![Vec::new(); columns.len()];
        for (i, line) in lines {
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != columns.len() {
                return Err(PlotError::Csv(format!(
                    "line {}: {} values, the header has {} columns",
                    i + 1,
                    cells.len(),
                    columns.len()
                )));
            }
            for (c, cell) in cells.iter().enumerate() {
                let v: f64 = cell.trim().parse().map_err(|_| {
                    PlotError::Csv(format!(
                        "line {}, column {} (`{}`): `{cell}` is not a number",
                        i + 1,
                        c + 1,
                        columns[c]
                    ))
                })?;
                values[c].push(v);
            }
        }
        if values[0].len() < 2 {
            return Err(PlotError::Csv("the CSV has fewer than two rows: nothing to plot".into()));
        }
        Ok(Self { columns, values })
    }

    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns.iter().position(|c| c == name).map(|i| self.values[i].as_slice())
    }

    /// Time `t` (s).
    pub fn time(&self) -> &[f64] {
        &self.values[0]
    }

    /// Robot names of a CSV of several robots (whose columns are
    /// `<robot>.rgl.U.theta`, …), in file order; empty for one robot.
    pub fn robots(&self) -> Vec<String> {
        let mut robots: Vec<String> = Vec::new();
        for c in &self.columns {
            if let Some(robot) = columns::robot_of_rhythm_phase(c)
                && !robots.iter().any(|r| r == robot)
            {
                robots.push(robot.to_string());
            }
        }
        robots
    }

    /// The columns of robot `name` of a CSV of several robots, as a table
    /// of one (`t` and its columns, the `<robot>.` prefix taken off);
    /// `None` unless `name` is one of [`Self::robots`].
    pub fn robot(&self, name: &str) -> Option<RunTable> {
        if !self.robots().iter().any(|r| r == name) {
            return None;
        }
        let prefix = format!("{name}.");
        let (columns, values): (Vec<String>, Vec<Vec<f64>>) = self
            .columns
            .iter()
            .zip(&self.values)
            .filter_map(|(c, v)| c.strip_prefix(&prefix).map(|c| (c.to_string(), v.clone())))
            .unzip();
        let columns = std::iter::once(columns::TIME.to_string()).chain(columns).collect();
        let values = std::iter::once(self.values[0].clone()).chain(values).collect();
        Some(RunTable { columns, values })
    }

    /// Unit names in file order (from the `rgl.U.theta` columns).
    pub fn units(&self) -> Vec<String> {
        self.columns.iter().filter_map(|c| columns::rhythm_unit(c).map(String::from)).collect()
    }

    /// The `quantity` columns of unit `unit`, in joint order.
    pub(crate) fn joint_columns(&self, quantity: JointColumn, unit: &str) -> Vec<&[f64]> {
        let mut found: Vec<(usize, &[f64])> = self
            .columns
            .iter()
            .enumerate()
            .filter_map(|(i, c)| Some((quantity.joint_of(c, unit)?, self.values[i].as_slice())))
            .collect();
        found.sort_by_key(|(k, _)| *k);
        found.into_iter().map(|(_, v)| v).collect()
    }
}
