//! The crack-map figures (the population, the crack states, each crack's dissipation)
//! and the hysteresis loops, drawn from the trace records of [`crate::study::trace`].

use super::Drawer;
use crate::plot::{CrackColour, Figure, LegendPos, Series};
use crate::solver::NodeState;
use crate::study::hysteresis::loop_integral;
use crate::study::tables::num;
use crate::study::trace::{dissipation_lambda, leg_name};

impl Drawer<'_> {
    pub(super) fn crack_maps(&mut self) -> Result<(), String> {
        let plan = self.plan;
        let want = plan.config.output.map_interaction;
        for p in 0..plan.config.population.len() {
            let cands: Vec<&crate::study::plan::Realisation> = plan
                .realisations
                .iter()
                .filter(|r| r.population == p && r.realisation == 0)
                .collect();
            let real = match want {
                Some(t) => cands.iter().min_by(|a, b| {
                    let da = a.interaction_target.map_or(f64::INFINITY, |x| (x - t).abs());
                    let db = b.interaction_target.map_or(f64::INFINITY, |x| (x - t).abs());
                    da.total_cmp(&db)
                }),
                None => cands.first(),
            }
            .ok_or("no realisation to draw")?;
            let set = real.cracks.as_ref().map_err(Clone::clone)?;
            let label = plan.config.population[p].label_or(p);
            let title = format!(
                "{label}: I = {:.4}{}",
                real.interaction,
                real.seed.map_or(String::new(), |s| format!(", seed {s}"))
            );
            self.save_map(set, CrackColour::Plain, &title, &format!("crack_map_p{p}"))?;
        }
        Ok(())
    }

    pub(super) fn state_maps(&mut self) -> Result<(), String> {
        let plan = self.plan;
        let g = &plan.groups[0];
        let set = plan.realisation_of(g).cracks.as_ref().map_err(Clone::clone)?;
        let mut csv = String::from("map,lambda,g,leg,crack,state\n");
        for (k, m) in plan.config.output.state_maps.iter().enumerate() {
            let states = self
                .traced(m.lambda)?
                .states_of(k)
                .ok_or_else(|| format!("state map {k}: not in the traced cycle's record"))?;
            let leg = leg_name(m.leg);
            for (j, s) in states.iter().enumerate() {
                csv.push_str(&format!(
                    "{k},{},{},{leg},{j},{}\n",
                    num(m.lambda),
                    num(m.g),
                    state_name(*s)
                ));
            }
            let title = format!("Crack states at λ = {}, g = {} ({leg})", num(m.lambda), num(m.g));
            self.save_map(
                set,
                CrackColour::State(states),
                &title,
                &format!("crack_states_{k}"),
            )?;
        }
        self.write_csv("crack_states.csv", &csv)
    }

    pub(super) fn dissipation_map(&mut self) -> Result<(), String> {
        let plan = self.plan;
        let g = &plan.groups[0];
        let lambda = dissipation_lambda(plan).ok_or("no λ")?;
        let set = plan.realisation_of(g).cracks.as_ref().map_err(Clone::clone)?;
        let cyc = self.traced(lambda)?;
        let unc = cyc.per_crack_uncoupled.as_ref();
        let mut csv = String::from("crack,x,y,a,phi,W,W_uncoupled\n");
        for (j, c) in set.cracks().iter().enumerate() {
            csv.push_str(&format!(
                "{j},{},{},{},{},{},{}\n",
                num(c.x),
                num(c.y),
                num(c.a),
                num(c.phi),
                num(cyc.per_crack[j]),
                unc.map_or(String::new(), |u| num(u[j]))
            ));
        }
        self.write_csv("crack_dissipation.csv", &csv)?;
        let title = format!(
            "Dissipation per cycle of each crack, λ = {} (W = {:.4e})",
            num(lambda),
            cyc.w
        );
        let colour = CrackColour::Value {
            values: cyc.per_crack.clone(),
            label: "W per cycle".into(),
        };
        self.save_map(set, colour, &title, "crack_dissipation")
    }

    pub(super) fn loops(&mut self) -> Result<(), String> {
        let plan = self.plan;
        let g = &plan.groups[0];
        let real = plan.realisation_of(g);
        real.cracks.as_ref().map_err(Clone::clone)?;
        if let Some(e) = self
            .records
            .iter()
            .find(|r| r.group == 0)
            .and_then(|r| r.setup_error.clone())
        {
            return Err(e);
        }
        let load = &plan.config.load[g.load];
        load.amplitude().ok_or("loops need a proportional load")?;
        let area = real.area.unwrap_or(1.0);
        for &lambda in &plan.config.output.loops {
            let pts = &self.traced(lambda)?.loop_points;
            let xs: Vec<f64> = pts.iter().map(|p| p.lambda_g).collect();
            let ys: Vec<f64> = pts.iter().map(|p| p.f1x).collect();
            let w_loop = loop_integral(&xs, &ys);
            let mut csv = String::from("g,lambda_g,F1_x,stress,strain,dissipation\n");
            for p in pts {
                csv.push_str(&format!(
                    "{},{},{},{},{},{}\n",
                    num(p.g),
                    num(p.lambda_g),
                    num(p.f1x),
                    num(p.stress),
                    num(p.strain),
                    num(p.dissipation)
                ));
            }
            let name = format!("loop_lambda_{}", num(lambda));
            self.write_csv(&format!("{name}.csv"), &csv)?;
            let mut a = Figure::new(
                &format!(
                    "Generalised displacement, λ = {}: loop area = W = {:.4e}",
                    num(lambda),
                    w_loop
                ),
                "load factor λg",
                "F₁·x (F₁ the nodal forces of p₀S₁)",
            );
            a.series.push(Series::line("", xs, ys));
            a.legend = LegendPos::Hidden;
            let mut b = Figure::new(
                &format!(
                    "Cracks' strain, λ = {}: loop area = W/A = {:.4e}",
                    num(lambda),
                    w_loop / area
                ),
                "oscillating stress λ g p₀",
                "S₁:Δε (cracks' strain conjugate to S₁)",
            );
            b.series.push(Series::line(
                "",
                pts.iter().map(|p| p.stress).collect(),
                pts.iter().map(|p| p.strain).collect(),
            ));
            b.legend = LegendPos::Hidden;
            self.save_stack(&[a, b], 2, &name)?;
        }
        Ok(())
    }
}

fn state_name(s: NodeState) -> &'static str {
    match s {
        NodeState::Open => "open",
        NodeState::Stick => "stick",
        NodeState::SlipPos => "slip+",
        NodeState::SlipNeg => "slip-",
    }
}
