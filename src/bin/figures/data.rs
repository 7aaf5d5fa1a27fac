//! Reading run outputs: the CSV tables a run writes (numbers only, one header row) and the
//! resolved scene stored with every cached run.

use std::path::Path;
use swellsph::scene::Scene;

/// A numeric CSV table: its header and rows.
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows, as parsed (`NaN` where the file says so).
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Reads `path`; every cell after the header must be a number.
    pub fn read(path: &Path) -> Result<Table, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .ok_or_else(|| format!("{}: empty", path.display()))?
            .split(',')
            .map(str::to_string)
            .collect();
        let mut rows = vec![];
        for (k, line) in lines.enumerate() {
            let row: Result<Vec<f64>, _> = line.split(',').map(str::parse::<f64>).collect();
            let row = row.map_err(|e| format!("{} line {}: {e}", path.display(), k + 2))?;
            if row.len() != header.len() {
                return Err(format!(
                    "{} line {}: {} cells, header has {}",
                    path.display(),
                    k + 2,
                    row.len(),
                    header.len()
                ));
            }
            rows.push(row);
        }
        Ok(Table { header, rows })
    }

    /// The index of column `name`.
    pub fn col(&self, name: &str) -> Result<usize, String> {
        self.header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("no column `{name}` in {:?}", self.header))
    }

    /// Column `name` as a vector.
    pub fn column(&self, name: &str) -> Result<Vec<f64>, String> {
        let c = self.col(name)?;
        Ok(self.rows.iter().map(|r| r[c]).collect())
    }

    /// Pairs `(x, y)` of two columns, over the rows that pass `keep`.
    pub fn pairs(
        &self,
        x: &str,
        y: &str,
        keep: impl Fn(&[f64]) -> bool,
    ) -> Result<Vec<(f64, f64)>, String> {
        let (cx, cy) = (self.col(x)?, self.col(y)?);
        Ok(self
            .rows
            .iter()
            .filter(|r| keep(r))
            .map(|r| (r[cx], r[cy]))
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .collect())
    }
}

/// The resolved scene a cached run was made from (`scene.toml` in its folder).
pub fn scene_of(dir: &Path) -> Result<Scene, String> {
    let path = dir.join("scene.toml");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    Scene::parse(&text, &path.display().to_string()).map_err(|e| e.to_string())
}
