// Long core calls from Python: the GIL released, Ctrl-C and progress callbacks honoured.
#pragma once

#include <pybind11/pybind11.h>

#include <optional>
#include <utility>

#include "hpso/interrupt.hpp"

namespace hpso::bindings {

namespace py = pybind11;

// Whether this is Python's main thread, the only one that runs signal handlers.
inline bool on_main_thread() {
    const py::object main = py::module_::import("threading").attr("main_thread")();
    return PyThread_get_thread_ident() == main.attr("ident").cast<unsigned long>();
}

// Runs call() with the GIL released under an interrupt scope (interrupt.hpp) whose poll
// takes the GIL back for a moment, at most every 10 ms, to run Python's signal handlers
// (PyErr_CheckSignals) and to hand a plan's progress to `progress` when it is callable.
// An exception raised there (KeyboardInterrupt from Ctrl-C, or the callback's own) stops
// the call and is raised from it; the core's Interrupted never reaches Python. Off the
// main thread without a callback there is nothing to poll, and calls on several Python
// threads then never wait for the GIL.
template <class Call>
auto interruptible(Call&& call, const py::object& progress = py::none()) {
    const bool report = !progress.is_none();
    if (!report && !on_main_thread()) {
        const py::gil_scoped_release release;
        return call();
    }
    std::optional<py::error_already_set> raised;
    const InterruptPoll poll = [&](const PlanProgress* where) {
        const py::gil_scoped_acquire gil;
        try {
            if (PyErr_CheckSignals() != 0) throw py::error_already_set();
            if (report && where != nullptr) progress(*where);
        } catch (py::error_already_set& error) {
            raised.emplace(std::move(error));
            return true;
        }
        return false;
    };
    try {
        auto result = [&] {
            const py::gil_scoped_release release;
            const InterruptScope scope(poll);
            return call();
        }();
        // The poll may have asked to stop after the last interruption point had passed.
        if (raised) throw std::move(*raised);
        return result;
    } catch (const Interrupted&) {
        if (raised) throw std::move(*raised);
        PyErr_SetNone(PyExc_KeyboardInterrupt);
        throw py::error_already_set();
    }
}

}  // namespace hpso::bindings
