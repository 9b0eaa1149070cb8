//! \file uninitialised.hpp
//! Storage that the code writes in full before reading it, allocated without a pass over it.
#pragma once

#include <memory>
#include <new>
#include <utility>

namespace hpso {

//! A std::allocator whose value-initialising construct() leaves a scalar uninitialised:
//! resize() then costs no pass over memory that the caller writes in full.
template <class T>
struct UninitialisedAllocator : std::allocator<T> {
    template <class U>
    struct rebind {
        using other = UninitialisedAllocator<U>;
    };
    UninitialisedAllocator() = default;
    template <class U>
    UninitialisedAllocator(const UninitialisedAllocator<U>&) noexcept {}  // NOLINT
    template <class U>
    void construct(U* p) noexcept {
        ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};

}  // namespace hpso
