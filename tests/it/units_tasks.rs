//! The unit parser of `--set` values and the parallel task runner of the studies (moved here
//! from unit tests in the library, so that `cargo test` does not compile the root crate a
//! second time in test mode: docs/build.md).

use std::sync::atomic::{AtomicUsize, Ordering};

use gaitlab::error::AppError;
use gaitlab::study::{Control, run_tasks_with};
use gaitlab::units::parse_value;

#[test]
fn suffixes_convert() {
    assert!((parse_value("2deg", "rad").unwrap() - 2f64.to_radians()).abs() < 1e-16);
    assert_eq!(parse_value("25kN/m", "N/m").unwrap(), 25000.0);
    assert_eq!(parse_value("30cm", "m").unwrap(), 0.3);
    assert_eq!(parse_value("1e-3", "m").unwrap(), 1e-3);
    assert_eq!(parse_value("0.3 m", "m").unwrap(), 0.3);
    assert_eq!(parse_value("860J", "J").unwrap(), 860.0);
    assert_eq!(parse_value("-2", "rad").unwrap(), -2.0);
}

#[test]
fn wrong_units_are_errors() {
    assert!(
        parse_value("2kg", "rad")
            .unwrap_err()
            .contains("not a unit of angle")
    );
    assert!(parse_value("abc", "m").is_err());
    assert!(
        parse_value("2furlongs", "m")
            .unwrap_err()
            .contains("unknown unit")
    );
    assert!(parse_value("inf", "m").is_err());
}

/// One worker thread, so that the tasks run in index order.
fn one_thread<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool of one thread")
        .install(f)
}

#[test]
fn tasks_after_a_cancel_do_not_run() {
    let control = Control::default();
    let ran = AtomicUsize::new(0);
    let tasks: Vec<usize> = (0..10).collect();
    let r = one_thread(|| {
        run_tasks_with(&tasks, "test", false, &control, |i| {
            ran.fetch_add(1, Ordering::SeqCst);
            if i == 3 {
                control.cancel();
            }
            i * i
        })
    });
    assert!(matches!(r, Err(AppError::Cancelled)), "{r:?}");
    // Tasks 0..=3 ran; none started after the cancel in task 3.
    assert_eq!(ran.load(Ordering::SeqCst), 4);
    assert_eq!(control.progress(), (4, 10));
    assert!(control.is_cancelled());
}

#[test]
fn a_cancelled_run_returns_the_cancelled_error() {
    let control = Control::default();
    let tasks: Vec<usize> = (0..6).collect();
    let r = one_thread(|| {
        run_tasks_with(&tasks, "test", false, &control, |i| {
            if i == 1 {
                control.cancel();
            }
            i
        })
    });
    assert!(matches!(r, Err(AppError::Cancelled)), "{r:?}");
    assert_eq!(control.progress(), (2, 6));
    assert_eq!(AppError::Cancelled.exit_code(), 130);
}

#[test]
fn an_uncancelled_run_counts_every_task() {
    let control = Control::default();
    assert_eq!(control.progress(), (0, 0));
    let tasks: Vec<usize> = (5..12).collect();
    let r = run_tasks_with(&tasks, "test", false, &control, |i| i + 1).expect("not cancelled");
    let expected: Vec<Option<usize>> = (6..13).map(Some).collect();
    assert_eq!(r, expected);
    assert_eq!(control.progress(), (7, 7));
    assert!(control.check().is_ok());
    // A clone shares the flag and the counts.
    let other = control.clone();
    other.cancel();
    assert!(matches!(control.check(), Err(AppError::Cancelled)));
    assert_eq!(other.progress(), (7, 7));
}
