/* threads.h over pthreads or Win32 (CRITICAL_SECTION, CONDITION_VARIABLE: Vista and later). */
#ifndef _WIN32
#define _POSIX_C_SOURCE 200809L      /* pthreads under -std=c99 */
#endif
#include <stdlib.h>

#ifdef _WIN32
#include <windows.h>
#else
#include <pthread.h>
#endif

#include "threads.h"

struct CmLock {
#ifdef _WIN32
    CRITICAL_SECTION mutex;
    CONDITION_VARIABLE changed;
#else
    pthread_mutex_t mutex;
    pthread_cond_t changed;
#endif
};

struct CmThread {
    void (*body)(void *);
    void *arg;
#ifdef _WIN32
    HANDLE handle;
#else
    pthread_t handle;
#endif
};

CmLock *cm_lock_new(void) {
    CmLock *lock = malloc(sizeof *lock);
    if (!lock) return NULL;
#ifdef _WIN32
    InitializeCriticalSection(&lock->mutex);
    InitializeConditionVariable(&lock->changed);
#else
    if (pthread_mutex_init(&lock->mutex, NULL) != 0) {
        free(lock);
        return NULL;
    }
    if (pthread_cond_init(&lock->changed, NULL) != 0) {
        pthread_mutex_destroy(&lock->mutex);
        free(lock);
        return NULL;
    }
#endif
    return lock;
}

void cm_lock_free(CmLock *lock) {
    if (!lock) return;
#ifdef _WIN32
    DeleteCriticalSection(&lock->mutex);     /* a CONDITION_VARIABLE has nothing to free */
#else
    pthread_cond_destroy(&lock->changed);
    pthread_mutex_destroy(&lock->mutex);
#endif
    free(lock);
}

void cm_lock(CmLock *lock) {
#ifdef _WIN32
    EnterCriticalSection(&lock->mutex);
#else
    pthread_mutex_lock(&lock->mutex);
#endif
}

void cm_unlock(CmLock *lock) {
#ifdef _WIN32
    LeaveCriticalSection(&lock->mutex);
#else
    pthread_mutex_unlock(&lock->mutex);
#endif
}

void cm_wait(CmLock *lock) {
#ifdef _WIN32
    SleepConditionVariableCS(&lock->changed, &lock->mutex, INFINITE);
#else
    pthread_cond_wait(&lock->changed, &lock->mutex);
#endif
}

void cm_wake(CmLock *lock) {
#ifdef _WIN32
    WakeAllConditionVariable(&lock->changed);
#else
    pthread_cond_broadcast(&lock->changed);
#endif
}

/* The thread's entry in each API's signature, calling body(arg). CreateThread (not _beginthreadex) is
   enough for a thread calling the C runtime: the one zig links on Windows is the universal CRT, a DLL,
   which sets up and frees its per-thread state itself. */
#ifdef _WIN32
static DWORD WINAPI trampoline(LPVOID thread) {
    ((CmThread *)thread)->body(((CmThread *)thread)->arg);
    return 0;
}
#else
static void *trampoline(void *thread) {
    ((CmThread *)thread)->body(((CmThread *)thread)->arg);
    return NULL;
}
#endif

CmThread *cm_thread_start(void (*body)(void *), void *arg) {
    CmThread *thread = malloc(sizeof *thread);
    if (!thread) return NULL;
    thread->body = body;
    thread->arg = arg;
#ifdef _WIN32
    thread->handle = CreateThread(NULL, 0, trampoline, thread, 0, NULL);
    if (thread->handle) return thread;
#else
    if (pthread_create(&thread->handle, NULL, trampoline, thread) == 0) return thread;
#endif
    free(thread);
    return NULL;
}

void cm_thread_join(CmThread *thread) {
#ifdef _WIN32
    WaitForSingleObject(thread->handle, INFINITE);
    CloseHandle(thread->handle);
#else
    pthread_join(thread->handle, NULL);
#endif
    free(thread);
}
