/* The few threading primitives the recorder's writer thread needs, over pthreads (Linux) or Win32
   (Windows): one lock with one condition variable, and a thread to start and join. Opaque, so that no
   file but threads.c includes <pthread.h> or <windows.h> for them. */
#ifndef CM_THREADS_H
#define CM_THREADS_H

typedef struct CmLock CmLock;        /* a mutex and the condition variable waited on under it */
typedef struct CmThread CmThread;

CmLock *cm_lock_new(void);           /* NULL: out of memory */
void cm_lock_free(CmLock *lock);
void cm_lock(CmLock *lock);
void cm_unlock(CmLock *lock);
void cm_wait(CmLock *lock);          /* held: release, sleep until cm_wake, hold again (may wake early) */
void cm_wake(CmLock *lock);          /* wake every waiter */

CmThread *cm_thread_start(void (*body)(void *), void *arg);   /* NULL: it could not be started */
void cm_thread_join(CmThread *thread);                          /* wait for its end and free it */

#endif
