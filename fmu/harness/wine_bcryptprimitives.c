/* bcryptprimitives.dll for Wine 8, which lacks it: Rust's standard library for Windows
 * (10 and later, where this DLL is part of the system) imports ProcessPrng from it, so
 * without it Wine 8 cannot load the FMU's DLL at all. This stand-in is placed beside the
 * harness only when the tests run the Windows FMU under Wine; it is never packaged.
 * ProcessPrng fills the buffer from the system's generator, as Windows documents it. */
#include <windows.h>
#include <bcrypt.h>

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T len) {
    while (len > 0) {
        ULONG n = len > 0x7fffffff ? 0x7fffffff : (ULONG)len;
        if (BCryptGenRandom(NULL, data, n, BCRYPT_USE_SYSTEM_PREFERRED_RNG) != 0) return FALSE;
        data += n;
        len -= n;
    }
    return TRUE;
}
