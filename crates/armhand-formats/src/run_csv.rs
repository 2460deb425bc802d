//! The columns of `run.csv`, the per-sample trajectory `armhand run` streams: one table of
//! name, unit and value, iterated by the streaming writer (from each [`Sample`] a
//! [`Recorder`](armhand::simulation::Recorder) sees), by the writer from a whole [`Trajectory`],
//! by Python's `run` dictionary and by `report`'s reader, so a column is named once.
//!
//! The names are the short signal names fixed by the design (`t`, `q1`, …, `F1`, `F_ref`,
//! `p1`, …; docs/columns.md gives their units); the order: time, the joints and their
//! reference, the endpoint and its reference, the endpoint error, the torques, each
//! finger's force, the force reference, each finger's pressure.

use armhand::simulation::{Sample, Trajectory};

/// What a column of `run.csv` holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunCell {
    /// `t`: the sample's time, s.
    T,
    /// `qK`: joint `K = j + 1`'s angle, rad.
    Q(usize),
    /// `qK_ref`: its reference, rad.
    QRef(usize),
    /// `x` (0) or `y` (1): the endpoint, m.
    P(usize),
    /// `x_ref` or `y_ref`: the desired endpoint, m.
    PRef(usize),
    /// `e_xy`: the endpoint error, m.
    EXy,
    /// `tauK`: joint `K`'s torque, N·m.
    Tau(usize),
    /// `FK`: finger `K = i + 1`'s force, N.
    Force(usize),
    /// `F_ref`: the force reference, N.
    FRef,
    /// `pK`: finger `K`'s commanded pressure, kPa.
    Pressure(usize),
}

impl RunCell {
    /// The column's value at sample `s` (a finger the sample does not have reads 0).
    pub fn of_sample(self, s: &Sample<'_>) -> f64 {
        match self {
            RunCell::T => s.t,
            RunCell::Q(j) => s.q[j],
            RunCell::QRef(j) => s.q_ref[j],
            RunCell::P(j) => s.p[j],
            RunCell::PRef(j) => s.p_ref[j],
            RunCell::EXy => s.e_xy,
            RunCell::Tau(j) => s.tau[j],
            RunCell::Force(i) => s.fingers.get(i).map_or(0.0, |f| f.force),
            RunCell::FRef => s.f_ref,
            RunCell::Pressure(i) => s.fingers.get(i).map_or(0.0, |f| f.pressure),
        }
    }

    /// The column's value at sample `k` of `tr` (`k < tr.len()`; a finger the trajectory
    /// does not have reads 0).
    pub fn of_trajectory(self, tr: &Trajectory, k: usize) -> f64 {
        match self {
            RunCell::T => tr.t[k],
            RunCell::Q(j) => tr.q[k][j],
            RunCell::QRef(j) => tr.q_ref[k][j],
            RunCell::P(j) => tr.p[k][j],
            RunCell::PRef(j) => tr.p_ref[k][j],
            RunCell::EXy => tr.e_xy[k],
            RunCell::Tau(j) => tr.tau[k][j],
            RunCell::Force(i) => tr.force.get(i).map_or(0.0, |f| f[k]),
            RunCell::FRef => tr.f_ref[k],
            RunCell::Pressure(i) => tr.pressure.get(i).map_or(0.0, |p| p[k]),
        }
    }
}

/// One column of `run.csv`: its name, its unit and what it holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunColumn {
    /// The column's name, as written.
    pub name: String,
    /// Its unit.
    pub unit: &'static str,
    /// What it holds.
    pub cell: RunCell,
}

/// The columns of `run.csv` of a hand with some number of fingers.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunColumns {
    columns: Vec<RunColumn>,
}

impl RunColumns {
    /// The columns of a run of a hand with `fingers` fingers.
    pub fn new(fingers: usize) -> RunColumns {
        let col = |name: String, unit, cell| RunColumn { name, unit, cell };
        let mut columns = vec![col("t".into(), "s", RunCell::T)];
        for j in 0..2 {
            columns.push(col(format!("q{}", j + 1), "rad", RunCell::Q(j)));
        }
        for j in 0..2 {
            columns.push(col(format!("q{}_ref", j + 1), "rad", RunCell::QRef(j)));
        }
        for (j, axis) in ["x", "y"].iter().enumerate() {
            columns.push(col(axis.to_string(), "m", RunCell::P(j)));
        }
        for (j, axis) in ["x", "y"].iter().enumerate() {
            columns.push(col(format!("{axis}_ref"), "m", RunCell::PRef(j)));
        }
        columns.push(col("e_xy".into(), "m", RunCell::EXy));
        for j in 0..2 {
            columns.push(col(format!("tau{}", j + 1), "N·m", RunCell::Tau(j)));
        }
        for i in 0..fingers {
            columns.push(col(format!("F{}", i + 1), "N", RunCell::Force(i)));
        }
        columns.push(col("F_ref".into(), "N", RunCell::FRef));
        for i in 0..fingers {
            columns.push(col(format!("p{}", i + 1), "kPa", RunCell::Pressure(i)));
        }
        RunColumns { columns }
    }

    /// Every column, in the file's order.
    pub fn columns(&self) -> &[RunColumn] {
        &self.columns
    }

    /// The header line, without its line break.
    pub fn header(&self) -> String {
        let names: Vec<&str> = self.columns.iter().map(|c| c.name.as_str()).collect();
        names.join(",")
    }

    fn line(&self, value: impl Fn(RunCell) -> f64) -> String {
        let mut b = ryu::Buffer::new();
        let mut out = String::with_capacity(24 * self.columns.len());
        for (c, col) in self.columns.iter().enumerate() {
            if c > 0 {
                out.push(',');
            }
            out.push_str(b.format_finite(value(col.cell)));
        }
        out.push('\n');
        out
    }

    /// The row of sample `s`, with its line break; numbers in their shortest round-trip
    /// form (the run's values are finite).
    pub fn format_sample(&self, s: &Sample<'_>) -> String {
        self.line(|c| c.of_sample(s))
    }

    /// The row of sample `k` of `tr`, with its line break, as [`format_sample`](Self::format_sample).
    pub fn format_trajectory_row(&self, tr: &Trajectory, k: usize) -> String {
        self.line(|c| c.of_trajectory(tr, k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The header the file has always had (scenario.md's column list, as written before the
    /// columns were one table).
    #[test]
    fn the_header_is_the_files() {
        assert_eq!(
            RunColumns::new(3).header(),
            "t,q1,q2,q1_ref,q2_ref,x,y,x_ref,y_ref,e_xy,tau1,tau2,F1,F2,F3,F_ref,p1,p2,p3"
        );
        assert_eq!(
            RunColumns::new(1).header(),
            "t,q1,q2,q1_ref,q2_ref,x,y,x_ref,y_ref,e_xy,tau1,tau2,F1,F_ref,p1"
        );
    }

    #[test]
    fn every_cell_reads_its_own_series() {
        let mut tr = Trajectory::with_capacity(2, 2);
        let v2 = |a: f64, b: f64| armhand::operators::signal::Vec2::new(a, b);
        for k in 0..2 {
            let o = 100.0 * k as f64;
            tr.t.push(o + 0.5);
            tr.q.push(v2(o + 1.0, o + 2.0));
            tr.q_ref.push(v2(o + 3.0, o + 4.0));
            tr.p.push(v2(o + 5.0, o + 6.0));
            tr.p_ref.push(v2(o + 7.0, o + 8.0));
            tr.e_xy.push(o + 9.0);
            tr.tau.push(v2(o + 10.0, o + 11.0));
            tr.f_ref.push(o + 14.0);
        }
        tr.force = vec![vec![12.0, 112.0], vec![13.0, 113.0]];
        tr.pressure = vec![vec![15.0, 115.0], vec![16.0, 116.0]];
        let c = RunColumns::new(2);
        assert_eq!(
            c.format_trajectory_row(&tr, 1),
            "100.5,101.0,102.0,103.0,104.0,105.0,106.0,107.0,108.0,109.0,110.0,111.0,112.0,113.0,114.0,115.0,116.0\n"
        );
    }
}
