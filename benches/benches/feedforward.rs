//! Per-step time of the feedforward for every generated robot (BDF 1 and 4,
//! h = 0.5 ms, the paper's circle), the generated functions alone, and the
//! plant simulation per sample.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use flexdae_model::Model;
use flexdae_robots::{ROBOTS, RobotVisitor};
use flexdae_sim::plant::{Accuracy, Plant};
use flexdae_sim::scenario::{Scenario, scenario};
use flexdae_solver::{Feedforward, Options};
use nalgebra::SVector;
use std::hint::black_box;

const H: f64 = 0.0005;
const STEPS: usize = 800;

struct Benches<'a> {
    c: &'a mut Criterion,
}

impl RobotVisitor for Benches<'_> {
    type Output = ();

    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, robot: R) {
        let name = R::INFO.name;
        let Ok(Scenario { x0, z }) = scenario(&robot, H, STEPS) else { return };
        // the whole trajectory, reported per step: criterion's time / STEPS
        for order in [1, 4] {
            let mut group = self.c.benchmark_group(format!("feedforward/{name}/bdf{order}"));
            group.throughput(criterion::Throughput::Elements(STEPS as u64));
            group.bench_function("trajectory", |b| {
                b.iter_batched(
                    || Feedforward::new(robot.clone(), H, order, x0, 0.0, Options::default()).unwrap(),
                    |mut ffw| {
                        for zk in &z[1..] {
                            if ffw.step(black_box(zk)).is_err() {
                                break; // a non-minimum-phase robot: the time up to the failure
                            }
                        }
                        ffw
                    },
                    BatchSize::SmallInput,
                )
            });
            group.finish();
        }
        let mut group = self.c.benchmark_group(format!("functions/{name}"));
        let a_a = SVector::<f64, N>::repeat(0.1);
        let z0 = z[0];
        let trig = flexdae_model::Trig::of(&x0.q_a);
        group.bench_function("newton_residual", |b| b.iter(|| robot.newton_residual(black_box(&x0), &a_a, &z0, &trig)));
        group.bench_function("newton_system", |b| b.iter(|| robot.newton_system(black_box(&x0), &a_a, 2000.0, 4e6, &z0, &trig)));
        group.bench_function("arm_residual_jacobians", |b| b.iter(|| robot.arm_residual_jacobians(black_box(&x0), &a_a)));
        group.bench_function("motor_torque", |b| b.iter(|| robot.motor_torque(black_box(&x0), &SVector::zeros())));
        group.finish();
        let mut group = self.c.benchmark_group(format!("plant/{name}"));
        let u = robot.motor_torque(&x0, &SVector::zeros()) + SVector::repeat(10.0);
        group.bench_function("sample", |b| {
            b.iter_batched(
                || Plant::new(robot.clone(), x0, 0.0, Accuracy::default()),
                |mut plant| plant.advance(black_box(&u), H, 1).map(|_| plant),
                BatchSize::SmallInput,
            )
        });
        group.finish();
    }
}

fn all(c: &mut Criterion) {
    for info in ROBOTS {
        flexdae_robots::visit(info.name, info.nominal_parameters, Benches { c }).expect("listed").expect("nominal parameters");
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = all
}
criterion_main!(benches);
