// cpp-httplib (Debian's libcpp-httplib) for the HTTP front end and its
// tests. It includes <resolv.h>, whose macro _res (glibc's resolver state)
// breaks any header included later that has a name _res (Eigen's matrix
// products do): undefined here, since nothing of tcpcal's uses it.
#ifndef TCPCAL_SERVER_HTTP_LIB_H_
#define TCPCAL_SERVER_HTTP_LIB_H_

#include <httplib.h>

#undef _res

#endif  // TCPCAL_SERVER_HTTP_LIB_H_
