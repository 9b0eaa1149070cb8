// Bindings generated from a struct's member list (hpso/describe.hpp): for a config the
// attributes, a keyword constructor whose defaults come from a default-constructed struct,
// __repr__ (to_string), __eq__, to_dict / from_dict, pickling and copying; for a result the
// read-only attributes, __repr__ and to_dict.
#pragma once

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <deque>
#include <limits>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "hpso/describe.hpp"

namespace hpso::bindings {

namespace py = pybind11;

// Any Python object passed where an integer member is expected; from_python checks it. Its
// caster takes every object and shows as an int in signatures and stubs.
struct IntArgument {
    py::object value;
};

}  // namespace hpso::bindings

namespace pybind11::detail {
template <>
struct type_caster<hpso::bindings::IntArgument> {
    PYBIND11_TYPE_CASTER(hpso::bindings::IntArgument,
                         io_name("typing.SupportsInt | typing.SupportsIndex", "int"));
    bool load(handle source, bool) {
        value.value = reinterpret_borrow<object>(source);
        return true;
    }
    static handle cast(const hpso::bindings::IntArgument& argument, return_value_policy,
                       handle) {
        return argument.value.inc_ref();
    }
};
}  // namespace pybind11::detail

namespace hpso::bindings {

// Whether the keyword constructor also takes its arguments by position.
enum class Arguments { Positional, KeywordOnly };

template <class T, class = void>
struct has_validate : std::false_type {};
template <class T>
struct has_validate<T, std::void_t<decltype(std::declval<const T&>().validate())>>
    : std::true_type {};

template <class T>
py::dict to_dict(const T& value);
template <class T>
T from_dict(const py::handle& dict, const std::string& where);

// The plain Python value of one member: a dict for a described struct, the label for an
// enum ("boundary"), else what pybind11 makes of it (int, float, bool, list).
template <class M>
py::object to_python(const M& value) {
    if constexpr (is_described_v<M>) {
        return to_dict(value);
    } else if constexpr (is_described_list_v<M>) {
        py::list out;
        for (const auto& item : value) out.append(to_dict(item));
        return std::move(out);
    } else if constexpr (std::is_enum_v<M>) {
        return py::str(enum_label(value));
    } else {
        return py::cast(value);
    }
}

template <class T>
py::dict to_dict(const T& value) {
    py::dict out;
    for_each_member<T>(
        [&](const auto& member) { out[member.name] = to_python(value.*member.pointer); });
    return out;
}

inline std::string type_name(const py::handle& value) {
    return py::str(py::type::handle_of(value).attr("__name__"));
}

[[noreturn]] inline void wrong_type(const std::string& where, const char* expected,
                                    const py::handle& value) {
    throw py::type_error(where + " must be " + expected + ", got " + type_name(value));
}

// `value` as a member of type M, strictly: no bool for a number, no float for an int, a
// dict (or the struct itself) for a described struct, a label or member for an enum.
// TypeError names `where` for a value of the wrong type.
template <class M>
M from_python(const py::handle& value, const std::string& where) {
    PyObject* raw = value.ptr();
    if constexpr (is_described_v<M>) {
        if (py::isinstance<M>(value)) return value.cast<M>();
        if (!PyDict_Check(raw)) wrong_type(where, "a dict or a config", value);
        return from_dict<M>(value, where);
    } else if constexpr (std::is_enum_v<M>) {
        if (py::isinstance<py::str>(value)) return parse_enum_label<M>(value.cast<std::string>());
        if (!py::isinstance<M>(value)) wrong_type(where, "a label string or an enum member", value);
        return value.cast<M>();
    } else if constexpr (std::is_same_v<M, bool>) {
        if (!PyBool_Check(raw)) wrong_type(where, "a bool", value);
        return raw == Py_True;
    } else if constexpr (std::is_integral_v<M>) {
        if (PyBool_Check(raw) || !PyIndex_Check(raw)) wrong_type(where, "an int", value);
        try {
            return value.cast<M>();
        } catch (const py::cast_error&) {
            throw py::value_error(where + " must be an integer in [" +
                                  std::to_string(std::numeric_limits<M>::min()) + ", " +
                                  std::to_string(std::numeric_limits<M>::max()) + "], got " +
                                  std::string(py::repr(value)));
        }
    } else if constexpr (std::is_floating_point_v<M>) {
        if (PyBool_Check(raw) || !(PyFloat_Check(raw) || PyIndex_Check(raw))) {
            wrong_type(where, "a number", value);
        }
        return value.cast<M>();
    } else {
        static_assert(std::is_same_v<M, std::vector<int>> || is_described_list_v<M>,
                      "no conversion for this member type");
        using Item = typename M::value_type;
        if (!PyList_Check(raw) && !PyTuple_Check(raw)) {
            wrong_type(where, is_described_list_v<M> ? "a list of dicts or configs" : "a list of ints",
                       value);
        }
        M out;
        const auto items = py::reinterpret_borrow<py::sequence>(value);
        for (std::size_t k = 0; k < items.size(); ++k) {
            out.push_back(from_python<Item>(items[k], where + "[" + std::to_string(k) + "]"));
        }
        return out;
    }
}

// A T from a dict of some of its members (the rest keep their defaults), validated. Keys
// that name no member raise ValueError naming the key; values of the wrong type TypeError.
template <class T>
T from_dict(const py::handle& dict, const std::string& where) {
    if (!PyDict_Check(dict.ptr())) wrong_type(where, "a dict", dict);
    T out{};
    for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(dict)) {
        if (!py::isinstance<py::str>(key)) wrong_type(where + " key", "a str", key);
        const std::string name = py::cast<std::string>(key);
        bool found = false;
        for_each_member<T>([&](const auto& member) {
            if (found || name != member.name) return;
            found = true;
            using M = typename std::decay_t<decltype(member)>::Type;
            out.*member.pointer = from_python<M>(value, where + "." + name);
        });
        if (!found) {
            std::string known;
            for_each_member<T>([&](const auto& member) {
                known += (known.empty() ? "" : ", ") + std::string(member.name);
            });
            throw py::value_error(where + " has no field '" + name + "'; fields: " + known);
        }
    }
    if constexpr (has_validate<T>::value) out.validate();
    return out;
}

// Text kept alive for pybind11 argument descriptions (it copies them, but only once the
// function is defined).
inline const char* keep_text(std::string text) {
    static std::deque<std::string> texts;
    return texts.emplace_back(std::move(text)).c_str();
}

// An integer member (not bool) crosses the binding as a Python int and is converted by
// from_python, so that a value beyond the member's range raises ValueError naming the field
// instead of pybind11's overload listing; other members keep their own type.
template <class M>
inline constexpr bool is_int_member_v = std::is_integral_v<M> && !std::is_same_v<M, bool>;
template <class M>
using ArgumentType = std::conditional_t<is_int_member_v<M>, IntArgument, M>;

template <class M>
M from_argument(ArgumentType<M> value, const std::string& where) {
    if constexpr (is_int_member_v<M>) {
        return from_python<M>(value.value, where);
    } else {
        return value;
    }
}

// The constructor argument of member I, its default taken from `defaults`.
template <class T, std::size_t I>
py::arg_v argument(const T& defaults) {
    constexpr auto members = Describe<T>::members();
    const auto& member = std::get<I>(members);
    using M = typename std::decay_t<decltype(member)>::Type;
    const M& value = defaults.*member.pointer;
    if constexpr (is_described_v<M>) {
        return py::arg_v(member.name, value, keep_text(std::string(Describe<M>::name) + "()"));
    } else if constexpr (is_described_list_v<M>) {
        return py::arg_v(member.name, value,
                         keep_text(std::string(Describe<T>::name) + "()." + member.name));
    } else if constexpr (std::is_enum_v<M>) {
        std::string label = enum_label(value);
        for (char& c : label) c = static_cast<char>(c >= 'a' && c <= 'z' ? c - 'a' + 'A' : c);
        return py::arg_v(member.name, value,
                         keep_text(std::string(EnumLabels<M>::name) + "." + label));
    } else {
        return py::arg_v(member.name, value);
    }
}

template <class T, std::size_t... I>
void define_constructor(py::class_<T>& cls, Arguments arguments, std::index_sequence<I...>) {
    using Members = decltype(Describe<T>::members());
    auto make = [](ArgumentType<typename std::tuple_element_t<I, Members>::Type>... values) {
        constexpr auto members = Describe<T>::members();
        T out{};
        ((out.*(std::get<I>(members).pointer) =
              from_argument<typename std::tuple_element_t<I, Members>::Type>(
                  std::move(values),
                  std::string(Describe<T>::name) + "." + std::get<I>(members).name)),
         ...);
        if constexpr (has_validate<T>::value) out.validate();
        return out;
    };
    const T defaults{};
    if (arguments == Arguments::KeywordOnly) {
        cls.def(py::init(make), py::kw_only(), argument<T, I>(defaults)...);
    } else {
        cls.def(py::init(make), argument<T, I>(defaults)...);
    }
}

// A config class: every member read-write, built, compared, printed, copied and pickled.
template <class T>
py::class_<T> bind_config(py::module_& m, const char* doc, Arguments arguments) {
    py::class_<T> cls(m, Describe<T>::name, doc);
    constexpr std::size_t count = std::tuple_size_v<decltype(Describe<T>::members())>;
    define_constructor(cls, arguments, std::make_index_sequence<count>{});
    const std::string name = Describe<T>::name;
    for_each_member<T>([&](const auto& member) {
        using M = typename std::decay_t<decltype(member)>::Type;
        if constexpr (is_int_member_v<M>) {
            const auto pointer = member.pointer;
            const std::string where = name + "." + member.name;
            cls.def_property(
                member.name, [pointer](const T& self) { return self.*pointer; },
                [pointer, where](T& self, const IntArgument& value) {
                    self.*pointer = from_python<M>(value.value, where);
                },
                member.doc);
        } else {
            cls.def_readwrite(member.name, member.pointer, member.doc);
        }
    });
    cls.def("__repr__", [](const T& value) { return to_string(value); })
        .def(
            "__eq__",
            [](const T& self, const py::object& other) -> py::object {
                if (!py::isinstance<T>(other)) {
                    return py::reinterpret_borrow<py::object>(Py_NotImplemented);
                }
                return py::bool_(members_equal(self, other.cast<const T&>()));
            },
            py::arg("other"), "Whether every field of `other` equals this one's.")
        .def("to_dict", &to_dict<T>,
             "Every field by name, nested configs as dicts and enums as labels: plain\n"
             "Python values that JSON and TOML can hold.")
        .def_static(
            "from_dict", [name](const py::dict& d) { return from_dict<T>(d, name); }, py::arg("d"),
            "The config with the fields `d` names (nested configs as dicts), the others at\n"
            "their defaults. ValueError for a key that names no field or a bad value,\n"
            "TypeError for a value of the wrong type.")
        .def("__copy__", [](const T& value) { return T(value); })
        .def(
            "__deepcopy__", [](const T& value, const py::dict&) { return T(value); },
            py::arg("memo"))
        .def(py::pickle([](const T& value) { return to_dict(value); },
                        [name](const py::dict& d) { return from_dict<T>(d, name); }));
    if constexpr (has_validate<T>::value) {
        cls.def("validate", &T::validate, "Raises ValueError naming the first bad field.");
    }
    return cls;
}

// A result class: every member read-only, printed, and as a dict.
template <class T>
py::class_<T> bind_result(py::module_& m, const char* doc) {
    py::class_<T> cls(m, Describe<T>::name, doc);
    for_each_member<T>(
        [&](const auto& member) { cls.def_readonly(member.name, member.pointer, member.doc); });
    cls.def("__repr__", [](const T& value) { return to_string(value); })
        .def("to_dict", &to_dict<T>, "Every field by name.");
    return cls;
}

}  // namespace hpso::bindings
