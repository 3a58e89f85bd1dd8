//! The batch gives the same bits on one thread as on two, and from run to run.

use flexdae_model::Model;
use flexdae_planar5dof::Planar5dof;
use flexdae_sim::batch::{Job, solve_batch};
use flexdae_sim::scenario::{Scenario, scenario};

#[test]
fn the_batch_is_bit_identical_across_thread_counts() {
    let robot = Planar5dof::nominal();
    let Scenario { x0, .. } = scenario(&robot, 0.0005, 300).unwrap();
    let mass = Planar5dof::INFO.parameter_index("rb3.mass").unwrap();
    let jobs: Vec<Job> = (0..6)
        .map(|i| {
            let mut parameters = robot.parameters().to_vec();
            parameters[mass] += -10.0 + 4.0 * i as f64;
            Job { parameters, h: 0.0005 }
        })
        .collect();
    let reference = |h: f64| scenario(&Planar5dof::nominal(), h, 300).unwrap().z;
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let solutions = pool.install(|| solve_batch::<Planar5dof, 3, 2>(&jobs, 4, &x0, &reference));
        solutions.into_iter().map(|s| s.unwrap().u.iter().flat_map(|u| u.iter().map(|v| v.to_bits())).collect::<Vec<u64>>()).collect::<Vec<_>>()
    };
    let one = run(1);
    assert_eq!(one, run(2), "one thread and two differ");
    assert_eq!(one, run(2), "two runs on two threads differ");
    assert!(one.windows(2).all(|w| w[0] != w[1]), "the jobs' tool masses differ, so must their torques");
}
