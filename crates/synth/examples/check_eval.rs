//! Evaluates the shared GenDexGrasp apple grasps with the `isaac` protocol (a sanity check of the evaluator).

fn main() {
    let Some(data) = geom::shared_data_dir() else {
        println!("skipped: no shared data");
        return;
    };
    let mut args = sim::cli::EvalArgs::new(
        data.join("reference/gendexgrasp_apple_grasps/apple_final_q.npy"),
        sim::Protocol::Isaac,
    );
    args.object = Some(data.join("multidex/objects/contactdb/apple/apple.stl"));
    match sim::cli::run_eval(&args) {
        Ok(r) => println!("{}", sim::cli::print_table(&r)),
        Err(e) => println!("error: {e}"),
    }
}
