use crate::common::*;
use hillbatch::{workload, ModelId};

#[test]
fn smoke() {
    for m in ModelId::ALL {
        let (pop, proto) = workload::w1(m, 1000, 1000, 7).unwrap();
        each_backend(|name, b| {
            let r = b.run(&pop, &proto).unwrap();
            eprintln!("{m} {name}: peak {:?} impulse {:?} final {:?} status {:?} {:.3}s", &r.summary.peak_force[..2], &r.summary.impulse[..2], &r.summary.final_force[..2], &r.status[..2], r.seconds);
        });
    }
}
