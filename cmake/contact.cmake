# contact sensor + camera tests (see cmake/contact.cmake owner: contact part)
