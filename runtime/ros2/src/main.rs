//! `lingo-ros2`: the ROS 2 node (docs/guides/ros2.md).

use std::process::ExitCode;

use lingo_core::status::Class;
use lingo_runtime::cli;
use lingo_runtime::pipeline::Pipeline;

fn main() -> ExitCode {
    let resolved = match lingo_ros2::args::from_env() {
        Ok(r) => r,
        Err(code) => return code,
    };
    let pipeline = match Pipeline::load(&resolved.settings.model) {
        Ok(p) => p,
        Err(e) => return cli::fail(Class::BadInput, &e),
    };
    match lingo_ros2::node::run(&resolved.identity, &resolved.settings, &pipeline) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => cli::fail(Class::Failure, &e),
    }
}
