//! Prints the certificate table of the demo scenarios (exploration aid).
use certificate::report;
use host_sim::controllers::ControllerKind;
use host_sim::scenario::run_variant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let names: Vec<&str> =
        if args.len() > 1 { args[1..].iter().map(|s| s.as_str()).collect() } else { vec!["spong1", "planar2"] };
    print!("{}", report::header());
    for name in names {
        for ff in [ControllerKind::Rigid, ControllerKind::Ff7, ControllerKind::Ff8] {
            let t = std::time::Instant::now();
            let run = run_variant(name, ff, 1.0, |_| {}).expect("run");
            match &run.certificate {
                Some(c) => print!("{}", report::lines(name, c)),
                None => println!("{name}: {:?}", run.certificate_note),
            }
            eprintln!(
                "  {name} {ff:?}: {:.1} s (certificate {:.1} s)",
                t.elapsed().as_secs_f64(),
                run.certificate.as_ref().map_or(0.0, |c| c.elapsed_s)
            );
        }
    }
}
